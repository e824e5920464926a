"""`vkpick devices`: the list, the chosen device and the override."""
import json


def test_devices_lists_lavapipe_or_gpu(vk):
    r = vk("devices")
    assert r.code == 0, r.err
    assert sum(line.startswith("* ") for line in r.out.splitlines()) == 1


def test_devices_json_one_chosen(vk):
    r = vk("devices", "--json")
    assert r.code == 0
    devices = json.loads(r.out)
    assert devices and sum(d["chosen"] for d in devices) == 1
    for d in devices:
        assert d["max_storage_buffer_range"] > 0 and d["type"] in {"discrete", "integrated", "virtual", "cpu", "other"}


def test_device_override_by_name_and_index(vk):
    devices = json.loads(vk("devices", "--json").out)
    last = len(devices) - 1
    chosen = json.loads(vk("devices", "--json", "--device", str(last)).out)
    assert chosen[last]["chosen"]
    name = devices[0]["name"].split()[0]
    chosen = json.loads(vk("devices", "--json", env={"VKPICK_DEVICE": name.lower()}).out)
    assert [d["name"].lower().find(name.lower()) >= 0 for d in chosen if d["chosen"]] == [True]


def test_unknown_device_is_an_error(vk):
    r = vk("pick", "--mesh", "builtin:tri", "--pixel", "1,1", "--device", "no-such-gpu")
    assert r.code != 0
    assert "no-such-gpu" in r.err
