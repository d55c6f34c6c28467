"""The model cache: keys that change with what was learned, atomic entries, a missing entry is None."""

from pdmission.model.arm import paper_arm
from pdmission.storage.cache import CACHE_ENV, ModelCache, cache_key, default_cache_dir


def test_keys_depend_on_every_part():
    arm = paper_arm()
    base = cache_key(arm=arm, solver="bp", settings={"hidden": 7}, seed=1)
    assert base == cache_key(arm=paper_arm(), solver="bp", settings={"hidden": 7}, seed=1)
    other_arm = arm.model_copy(update={"home": [0, -90, 0, 170, -90, 0]})
    assert cache_key(arm=other_arm, solver="bp", settings={"hidden": 7}, seed=1) != base
    assert cache_key(arm=arm, solver="bp", settings={"hidden": 8}, seed=1) != base
    assert cache_key(arm=arm, solver="bp", settings={"hidden": 7}, seed=2) != base


def test_store_and_load(tmp_path):
    cache = ModelCache(tmp_path / "models")
    assert cache.load("bp", "k") is None
    path = cache.store("bp", "k", b"weights")
    assert cache.load("bp", "k") == b"weights" and path.parent == tmp_path / "models"
    assert [p.name for p in path.parent.iterdir()] == ["bp-k.pt"]


def test_default_directory_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "mine"))
    assert default_cache_dir() == tmp_path / "mine"
    monkeypatch.delenv(CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "pdmission"
