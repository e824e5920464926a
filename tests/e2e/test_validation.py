"""The validation canary and the CLI's exit code for Vulkan failures: with validation on, a
deliberately invalid Vulkan call (VKPICK_TEST_INVALID_CALL, test-only) fails the run with
exit code 1 and the layer's message on stderr, also when the message comes while the device
is destroyed after the command's work is done; asking for validation where the layer cannot
be loaded is a Vulkan failure (exit 1), never a run with validation silently off."""
import pytest

PICK = ("pick", "--mesh", "builtin:room", "--pixel", "320,240")


def on(**env):
    return {"VKPICK_VALIDATION": "1", **env}


def test_an_invalid_call_fails_the_run_with_the_message(vk):
    r = vk(*PICK, env=on(VKPICK_TEST_INVALID_CALL="1"), check_validation=False)
    assert r.code == 1, (r.code, r.err)
    assert "vkpick: validation: " in r.err and "VUID-VkBufferCreateInfo-usage" in r.err, r.err
    assert "Vulkan validation reported" in r.err, r.err
    assert r.out == ""


@pytest.mark.parametrize("command", ["pick", "serve"])
def test_a_message_at_teardown_fails_the_run(vk, command):
    # A buffer left alive is reported by vkDestroyDevice, after the command's own check.
    args = PICK if command == "pick" else ("serve", "--mesh", "builtin:tri")
    r = vk(*args, env=on(VKPICK_TEST_INVALID_CALL="teardown"), check_validation=False)
    assert r.code == 1, (r.code, r.err)
    assert "vkpick: validation: " in r.err and "vkDestroyDevice" in r.err, r.err
    assert "Vulkan validation reported 1 message(s) in this run" in r.err, r.err
    if command == "pick":
        # The work itself was done and printed before the device went.
        assert r.json_lines()[0]["hit"] is True


def test_the_switch_is_ignored_without_validation(vk):
    r = vk(*PICK, env={"VKPICK_VALIDATION": "0", "VKPICK_TEST_INVALID_CALL": "1"})
    assert r.code == 0, r.err
    assert "validation" not in r.err
    assert r.json_lines()[0]["hit"] is True


def test_validation_that_cannot_be_loaded_is_a_vulkan_failure(vk, tmp_path):
    # VK_LAYER_PATH replaces the loader's layer folders: the validation layer is not found.
    r = vk(*PICK, env=on(VK_LAYER_PATH=str(tmp_path), VK_ADD_LAYER_PATH=""))
    assert r.code == 1, (r.code, r.err)
    assert "validation unavailable" in r.err and "VK_LAYER_KHRONOS_validation" in r.err, r.err
    assert r.out == ""
