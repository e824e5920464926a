"""deploy/kubernetes/*.yaml against the Kubernetes API schema of K8S_VERSION (the schemas
kubernetes-validate bundles, python/requirements.txt; no cluster), in strict mode: a field
the API does not know is an error, as `kubectl apply --validate=strict` makes it. Then what
docs/service.md says of them: every container's readiness probe asks GET /v1/health and
fails on a non-200 answer, a liveness probe, CPU and memory requests, and one
`nvidia.com/gpu` in the GPU Deployment and none in the lavapipe one; each Service selects
its Deployment's pods and targets a port they have.

The manifests are only checked here, never applied to a cluster. Under ctest this file runs
with the .venv's python (tests/CMakeLists.txt), where scripts/setup installs the package."""
import pathlib
import re

import pytest
import yaml

kubernetes_validate = pytest.importorskip(
    "kubernetes_validate", reason="kubernetes-validate is not installed (python/requirements.txt, scripts/setup)")

DEPLOY = pathlib.Path(__file__).resolve().parents[2] / "deploy/kubernetes"
K8S_VERSION = "1.34"  # a schema kubernetes-validate 1.37.0 bundles (1.25 to 1.37)
GPU = "nvidia.com/gpu"
# Every manifest, with whether its pods take a GPU: a new file must be named here.
VARIANTS = {"vkpick.yaml": "gpu", "vkpick-lavapipe.yaml": "cpu"}
FILES = sorted(p for p in DEPLOY.rglob("*") if p.suffix in (".yaml", ".yml"))


def documents(path):
    docs = [d for d in yaml.safe_load_all(path.read_text()) if d is not None]
    assert docs, f"{path.name} holds no document"
    return docs


def test_every_manifest_has_a_variant():
    assert sorted(p.name for p in FILES) == sorted(VARIANTS), (
        "deploy/kubernetes and VARIANTS name different files")


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_schema_strict(path):
    for doc in documents(path):
        name = f"{path.name}: {doc.get('kind')}/{doc.get('metadata', {}).get('name')}"
        problem = None  # failed outside the except, without the validator's whole traceback
        try:
            version = kubernetes_validate.validate(doc, K8S_VERSION, strict=True)
        except kubernetes_validate.ValidationError as e:
            where = ".".join(str(p) for p in e.path) or "<root>"
            problem = f"{name} is not a valid {K8S_VERSION} object (strict) at {where}: {e.message}"
        except kubernetes_validate.SchemaNotFoundError as e:
            problem = f"{name}: no {K8S_VERSION} schema for it: {e.message}"
        if problem:
            pytest.fail(problem)
        assert version == K8S_VERSION, (name, version)  # no fallback to an older schema


def probe_asks(probe, port, path):
    """Whether the probe sends GET path to port (httpGet, or curl in an exec probe)."""
    if "httpGet" in probe:
        g = probe["httpGet"]
        return g.get("path") == path and g.get("port") in port
    command = " ".join(probe.get("exec", {}).get("command", []))
    return any(f"127.0.0.1:{p}{path}" in command or f"localhost:{p}{path}" in command
               for p in port if isinstance(p, int))


def fails_on_error_status(probe):
    """An httpGet probe fails on a status >= 400 by itself; curl does only with -f."""
    if "httpGet" in probe:
        return True
    command = " ".join(probe.get("exec", {}).get("command", []))
    return re.search(r"\bcurl\b[^|;]*\s(-[a-zA-Z]*f[a-zA-Z]*|--fail)\b", command) is not None


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_what_the_deployment_needs(path):
    docs = documents(path)
    deployments = [d for d in docs if d["kind"] == "Deployment"]
    services = [d for d in docs if d["kind"] == "Service"]
    assert deployments and services, f"{path.name}: a Deployment and a Service"
    for dep in deployments:
        pod = dep["spec"]["template"]
        labels = pod["metadata"]["labels"]
        assert dep["spec"]["selector"]["matchLabels"].items() <= labels.items(), dep["metadata"]["name"]
        for c in pod["spec"]["containers"]:
            where = f"{path.name}: {dep['metadata']['name']}/{c['name']}"
            ports = c.get("ports", [])
            assert ports, f"{where}: no container port"
            port = {p["containerPort"] for p in ports} | {p["name"] for p in ports if "name" in p}
            ready = c.get("readinessProbe")
            assert ready, f"{where}: no readiness probe"
            assert probe_asks(ready, port, "/v1/health"), (
                f"{where}: the readiness probe does not ask /v1/health: {ready}")
            assert fails_on_error_status(ready), (
                f"{where}: the readiness probe passes on a 503 (curl without -f): {ready}")
            live = c.get("livenessProbe")
            assert live and any(k in live for k in ("httpGet", "exec", "tcpSocket", "grpc")), (
                f"{where}: no liveness probe")
            resources = c.get("resources", {})
            requests, limits = resources.get("requests", {}), resources.get("limits", {})
            assert "cpu" in requests and "memory" in requests, f"{where}: requests {requests}"
            if VARIANTS[path.name] == "gpu":
                # An extended resource's request must equal its limit (the API server's rule).
                assert str(requests.get(GPU)) == "1" and str(limits.get(GPU)) == "1", (
                    f"{where}: one {GPU} requested and limited: {resources}")
            else:
                assert GPU not in requests and GPU not in limits, f"{where}: lavapipe takes no GPU: {resources}"
    for svc in services:
        selector = svc["spec"]["selector"]
        chosen = [d for d in deployments if selector.items() <= d["spec"]["template"]["metadata"]["labels"].items()]
        assert chosen, f"{path.name}: Service {svc['metadata']['name']} selects no pod of this file"
        for sp in svc["spec"]["ports"]:
            target = sp.get("targetPort", sp["port"])
            for d in chosen:
                have = [p for c in d["spec"]["template"]["spec"]["containers"] for p in c.get("ports", [])]
                assert any(target in (p["containerPort"], p.get("name")) for p in have), (
                    f"{path.name}: Service port {sp} targets no port of {d['metadata']['name']}")


def test_the_variants_can_run_side_by_side():
    """Applied together in one namespace: no Deployment selects another's pods (they would
    fight over them), and a Service two files define is the same in both."""
    deployments, services = [], {}
    for path in FILES:
        for doc in documents(path):
            if doc["kind"] == "Deployment":
                deployments.append(doc)
            elif doc["kind"] == "Service":
                name = doc["metadata"]["name"]
                assert services.setdefault(name, doc) == doc, f"Service {name} differs between the files"
    names = [d["metadata"]["name"] for d in deployments]
    assert len(set(names)) == len(names), names
    for d in deployments:
        selector = d["spec"]["selector"]["matchLabels"]
        for other in deployments:
            if other is not d:
                labels = other["spec"]["template"]["metadata"]["labels"]
                assert not selector.items() <= labels.items(), (
                    f"Deployment {d['metadata']['name']} selects the pods of {other['metadata']['name']}")
