"""The builtin FMU cache lookup: every input of a build changes the key and rebuilds."""

import shutil
from pathlib import Path

import pytest

from rotorcosim.fmus import builder, cache
from rotorcosim.fmus.builtin import builtin_fmu
from rotorcosim.models import registry

VERSIONS = {"rotorcosim": "0.1.0", "casadi": "3.6.7", "numpy": "2.1.0", "scipy": "1.14.1",
            "fmpy": "0.3.32"}


def key(name="tdb", options=None, sources="s0", versions=None):
    return cache.builtin_key(name, {"n_substeps": 10} if options is None else options,
                             sources=sources, versions=versions or VERSIONS)


def test_key_is_stable_and_ignores_use_cache():
    assert key() == key()
    assert key(options={"n_substeps": 10, "use_cache": False}) == key()


@pytest.mark.parametrize("change", [
    {"name": "amb"},
    {"options": {"n_substeps": 4}},
    {"options": {"n_substeps": 10, "method": "trapezoidal"}},
    {"options": {"n_substeps": 10, "max_step": 1e-6}},
    {"options": {"n_substeps": 10, "quiet_substeps": 2}},
    {"options": {"n_substeps": 10, "default_step": 1e-5}},
    {"options": {"n_substeps": 10, "pole_model": "independent"}},   # a factory option
    {"sources": "s1"},
] + [{"versions": {**VERSIONS, dist: VERSIONS[dist] + ".post1"}} for dist in VERSIONS],
    ids=lambda c: next(iter(c)) + ":" + str(next(iter(c.values()))))
def test_each_input_of_the_build_changes_the_key(change):
    assert key(**change) != key()


def test_compiler_is_part_of_the_key(monkeypatch):
    before = key()
    monkeypatch.setenv("CC", "/nonexistent/other-cc")
    assert key() != before


def test_source_digest_sees_equations_parameters_and_wrapper(tmp_path):
    """A copy of the real ``models`` and ``fmus`` folders: one byte anywhere changes it."""
    dirs = [tmp_path / "models", tmp_path / "fmus"]
    for src, dst in zip(cache._package_dirs(cache.SOURCE_PACKAGES), dirs):
        shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    base = cache.source_digest(dirs)
    assert cache.source_digest(dirs) == base
    (dirs[0] / "bearings" / "__pycache__").mkdir(exist_ok=True)
    (dirs[0] / "bearings" / "__pycache__" / "x.pyc").write_bytes(b"bytecode")
    assert cache.source_digest(dirs) == base          # compiled bytecode is not source
    edits = [dirs[0] / "bearings" / "tdb.py",          # an equation module
             dirs[0] / "data" / "table1.toml",        # the parameter file
             dirs[1] / "c" / "fmi2_wrapper.c",        # the FMI wrapper
             dirs[1] / "codegen.py"]                  # the code generator
    for path in edits:
        assert path.is_file(), path
        text = path.read_bytes()
        path.write_bytes(text + b"\n")
        assert cache.source_digest(dirs) != base, path
        path.write_bytes(text)
        assert cache.source_digest(dirs) == base
    (dirs[0] / "new_component.py").write_text("X = 1\n")
    assert cache.source_digest(dirs) != base


@pytest.fixture
def counted(monkeypatch, tmp_path):
    """A fresh cache; counts the components constructed and the builds."""
    monkeypatch.setenv("ROTORCOSIM_CACHE", str(tmp_path / "cache"))
    calls = {"component": 0, "build": 0}
    make, build = registry.builtin_component, builder.build_fmu

    def component(*a, **k):
        calls["component"] += 1
        return make(*a, **k)

    def build_fmu(*a, **k):
        calls["build"] += 1
        return build(*a, **k)

    monkeypatch.setattr(registry, "builtin_component", component)
    monkeypatch.setattr(builder, "build_fmu", build_fmu)
    return calls


def test_hit_constructs_nothing_and_each_change_rebuilds(counted, monkeypatch):
    first = builtin_fmu("jeffcott", n_substeps=10)
    assert counted == {"component": 1, "build": 1}
    assert builtin_fmu("jeffcott", n_substeps=10) == first      # hit: no component, no build
    assert counted == {"component": 1, "build": 1}
    other = builtin_fmu("jeffcott", n_substeps=7)                # a build option
    assert counted == {"component": 2, "build": 2} and other != first
    assert builtin_fmu("jeffcott", n_substeps=10, use_cache=False).is_file()
    assert counted["build"] == 3                                 # no lookup without the cache
    monkeypatch.setattr(cache, "source_digest", lambda dirs=None: "edited source")
    assert builtin_fmu("jeffcott", n_substeps=10) == first       # same content, found again
    assert counted["build"] == 4
    real_versions = cache._versions
    monkeypatch.setattr(cache, "_versions", lambda: {**real_versions(), "casadi": "9.9"})
    builtin_fmu("jeffcott", n_substeps=10)
    assert counted["build"] == 5
    assert builtin_fmu("jeffcott", n_substeps=10) == first       # and then a hit again
    assert counted["build"] == 5


def test_a_removed_fmu_is_built_again(counted):
    first = builtin_fmu("jeffcott")
    Path(first).unlink()
    assert builtin_fmu("jeffcott").is_file()
    assert counted["build"] == 2


def test_unknown_builtin_still_fails_with_its_message(counted):
    with pytest.raises(ValueError, match="unknown builtin component 'nope'"):
        builtin_fmu("nope")
