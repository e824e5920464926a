# vkpick serve on GPU nodes: a Deployment of replicas and a Service in front of them.
# The token comes from a Secret (kubectl create secret generic vkpick-token
# --from-file=token=./token); the scene from a ConfigMap or volume at /srv/vkpick/scene.
# The image holds /usr/local/bin/vkpick, the Vulkan loader and curl (for the probes).
# The GPU is requested as the NVIDIA device plugin exposes it (nvidia.com/gpu); the
# container runtime then mounts the driver, whose Vulkan ICD the loader finds
# (NVIDIA_DRIVER_CAPABILITIES must include graphics for Vulkan). For CPU-only nodes see
# vkpick-lavapipe.yaml; its pods share this Service (it selects app: vkpick, not the variant).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vkpick
  labels: {app: vkpick, variant: gpu}
spec:
  replicas: 3
  selector:
    matchLabels: {app: vkpick, variant: gpu}
  template:
    metadata:
      labels: {app: vkpick, variant: gpu}
    spec:
      terminationGracePeriodSeconds: 40  # SIGTERM finishes what is in flight (--request-timeout-ms 30000)
      containers:
        - name: vkpick
          image: registry.example.com/vkpick:latest
          args: [serve, --mesh, /srv/vkpick/scene/model.obj, --camera, /srv/vkpick/scene/camera.json,
                 --listen, "0.0.0.0:8080", --allow-remote, --token-file, /etc/vkpick/token]
          env:
            - {name: NVIDIA_DRIVER_CAPABILITIES, value: "compute,utility,graphics"}
            - {name: VKPICK_VALIDATION, value: "0"}
          ports:
            - {name: http, containerPort: 8080}
          resources:
            requests: {cpu: "2", memory: 2Gi, nvidia.com/gpu: 1}
            limits: {memory: 4Gi, nvidia.com/gpu: 1}
          # Every request needs the token, the probes too: exec probes read it from the Secret.
          # Ready only while health is "ok" (recovering, stalled and shutting_down are 503).
          readinessProbe:
            exec:
              command: [sh, -c, 'curl -fsS -m 2 -H "Authorization: Bearer $(cat /etc/vkpick/token)" http://127.0.0.1:8080/v1/health']
            periodSeconds: 2
            failureThreshold: 1
          # Alive while it answers at all (info never waits for the device). A device that
          # cannot be made again ends the process with status 3, and Kubernetes restarts it.
          livenessProbe:
            exec:
              command: [sh, -c, 'curl -sS -m 5 -o /dev/null -H "Authorization: Bearer $(cat /etc/vkpick/token)" http://127.0.0.1:8080/v1/info']
            initialDelaySeconds: 30
            periodSeconds: 10
            failureThreshold: 3
          startupProbe:
            exec:
              command: [sh, -c, 'curl -sS -m 2 -o /dev/null -H "Authorization: Bearer $(cat /etc/vkpick/token)" http://127.0.0.1:8080/v1/info']
            periodSeconds: 2
            failureThreshold: 60
          volumeMounts:
            - {name: token, mountPath: /etc/vkpick, readOnly: true}
            - {name: scene, mountPath: /srv/vkpick/scene, readOnly: true}
      volumes:
        - name: token
          secret: {secretName: vkpick-token}
        - name: scene
          configMap: {name: vkpick-scene}
---
apiVersion: v1
kind: Service
metadata:
  name: vkpick
spec:
  selector: {app: vkpick}
  ports:
    - {name: http, port: 80, targetPort: http}
