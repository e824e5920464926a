"""The pipeline cache (docs/architecture.md, "Pipeline cache"): a file under
$XDG_CACHE_HOME/vkpick written on the first run and read on the next, the answer the same
either way; a truncated or corrupt file is a warning and a fresh start, never an error;
VKPICK_NO_PIPELINE_CACHE=1 writes nothing. Each test has its own cache folder."""
import pytest

ARGS = ("pick", "--mesh", "builtin:room", "--pixel", "320,240", "--pixel", "5,5")


def cache_files(cache):
    folder = cache / "vkpick"
    return sorted(folder.iterdir()) if folder.is_dir() else []


def pick(vk, cache, **env):
    return vk(*ARGS, env={"XDG_CACHE_HOME": str(cache), **env})


def test_first_run_writes_the_cache_and_the_second_reads_it(vk, tmp_path):
    cold = pick(vk, tmp_path)
    assert cold.code == 0, cold.err
    files = cache_files(tmp_path)
    assert len(files) == 1, files
    first = files[0].read_bytes()
    assert first[:4] == b"VKPC" and len(first) > 16
    warm = pick(vk, tmp_path)
    assert warm.code == 0, warm.err
    assert warm.out == cold.out
    assert "warning" not in warm.err, warm.err
    # A warm start compiles nothing, so it does not write the file again.
    assert cache_files(tmp_path)[0].read_bytes() == first


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage"])
def test_a_damaged_cache_is_a_warning_and_a_fresh_start(vk, tmp_path, damage):
    reference = pick(vk, tmp_path)
    assert reference.code == 0, reference.err
    (path,) = cache_files(tmp_path)
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "flip":
        data[len(data) // 2] ^= 0xFF
    else:
        data = bytearray(b"not a pipeline cache at all")
    path.write_bytes(bytes(data))
    r = pick(vk, tmp_path)
    assert r.code == 0, r.err
    assert r.out == reference.out
    assert "warning: ignoring the pipeline cache" in r.err, r.err
    # The run compiled afresh and wrote a good file back: the next one is quiet.
    again = pick(vk, tmp_path)
    assert again.code == 0 and "warning" not in again.err, again.err


def test_no_pipeline_cache_writes_nothing(vk, tmp_path):
    r = pick(vk, tmp_path, VKPICK_NO_PIPELINE_CACHE="1")
    assert r.code == 0, r.err
    assert cache_files(tmp_path) == []


def test_an_unwritable_cache_folder_is_a_warning(vk, tmp_path):
    (tmp_path / "vkpick").write_text("a file where the folder should be")
    r = pick(vk, tmp_path)
    assert r.code == 0, r.err
    assert "warning: cannot write the pipeline cache" in r.err, r.err
