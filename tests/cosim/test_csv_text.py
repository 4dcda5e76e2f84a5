"""The C formatter of results.csv: the bytes of repr for every kind of double, and its fallback."""

import os
import subprocess
import sys
import types

import numpy as np
import pytest
from test_csv_writer import reference_text

from rotorcosim.cosim import clib, csvtext
from rotorcosim.cosim.results import CsvStream, Results, write_csv


def repr_bytes(table) -> bytes:
    return csvtext.repr_rows(table).encode("ascii")


def assert_same_text(fast, table):
    """``fast`` is the repr text of ``table``; else name the first numbers that differ."""
    assert fast is not None, "the C formatter refused the table"
    fast, slow = bytes(fast), repr_bytes(table)
    if fast != slow:
        pairs = [(a, b) for a, b in zip(fast.replace(b"\n", b",").split(b","),
                                        slow.replace(b"\n", b",").split(b",")) if a != b]
        pytest.fail(f"C formatter != repr: first differences (C, repr) {pairs[:5]}; "
                    f"lengths {len(fast)}, {len(slow)}")


@np.errstate(over="ignore")  # the infinities made are left out
def awkward_doubles(rng, n_bits=300_000) -> np.ndarray:
    """Random 64-bit patterns (finite ones) and the values where notations change."""
    bits = rng.integers(0, 2**64, size=n_bits, dtype=np.uint64, endpoint=False)
    x = bits.view(np.float64)
    x = x[np.isfinite(x)]
    sub = (rng.integers(1, 2**52, size=5000, dtype=np.uint64)
           | (rng.integers(0, 2, 5000, dtype=np.uint64) << np.uint64(63))).view(np.float64)
    decades = np.array([float(f"1e{k}") for k in range(-323, 309)])
    # every decimal exponent: its power of ten, three doubles either side, random mantissas
    near = [np.nextafter(decades, s * np.inf) for s in (1, -1)]
    around = np.concatenate([decades, *near, np.nextafter(near[0], np.inf),
                             np.nextafter(near[1], -np.inf)])
    mantissas = (rng.uniform(1, 10, (40, decades.size)) * decades).ravel()
    edges = np.array([1e-5, 1e-4, 1e16, 1e-9, 1e-10, 1e-6, 9.999999999999999e-6,
                      9999999999999998.0, 0.0001 - 1e-20, 5e-324, 1.7976931348623157e308])
    steps = np.concatenate([np.nextafter(edges, s * np.inf) for s in (1, -1)]
                           + [edges * (1 + k * 2.0**-52) for k in range(-4, 5) if k])
    ints = np.concatenate([rng.integers(-2**53, 2**53, 20000).astype(float),
                           np.round(rng.normal(size=20000) * 1e4), np.arange(-100.0, 101.0),
                           rng.integers(-10**18, 10**18, 5000).astype(float)])
    twos = np.ldexp(1.0, np.arange(-1074, 1024))
    small = rng.uniform(1e-10, 1e-3, 30000) * rng.choice([-1, 1], 30000)
    parts = [x, sub, around, mantissas, steps, ints, twos, small, [0.0, -0.0]]
    values = np.concatenate([np.concatenate([p, -np.asarray(p)]) for p in parts])
    values = values[np.isfinite(values)]
    rng.shuffle(values)
    return values


def finite_results(n=20_000) -> Results:
    """Rows of awkward doubles, finite but for three rows (one block takes the repr path)."""
    values = awkward_doubles(np.random.default_rng(5))[:4 * n].reshape(n, 4)
    values[9000:9003, 1] = [np.nan, np.inf, -np.inf]
    return Results(time=np.arange(n) * 1e-5, names=("a.x", "b.y", "c.z", "d.w"), values=values)


def test_the_c_formatter_is_available_here():
    assert csvtext.unavailable() is None


@pytest.mark.parametrize("columns", [1, 14])
def test_random_doubles_give_the_bytes_of_repr(columns):
    rng = np.random.default_rng(16 + columns)
    values = awkward_doubles(rng)
    assert values.size > 300_000
    table = values[:values.size // columns * columns].reshape(-1, columns)
    for lo in range(0, len(table), 8192):  # the blocks results.csv is written in
        block = table[lo:lo + 8192]
        assert_same_text(csvtext.fast_rows(block), block)


def test_the_c_pass_refuses_text_it_does_not_expect():
    lib = csvtext._load()
    def c_pass(text: bytes):
        out = np.empty(lib["capacity"](len(text)), dtype=np.uint8)
        n = lib["rows"](text, len(text), out.ctypes.data)
        return None if n < 0 else out[:n].tobytes()

    assert c_pass(b"[[1e-7,0.00003],[-0.0,1e+16],[-0.000012,1.5e-9]]") == \
        b"1e-07,3e-05\n-0.0,1e+16\n-1.2e-05,1.5e-09\n"
    for bad in (b"[[null]]", b"[[1.0,NaN]]", b"[[1e5]]", b"[[1e+5]]", b"[[1e]]", b"[[1e-]]",
                b"[[0.00000]]", b"[[1.0]", b"[1.0]]", b"[[1.0],]", b"[[1.0]]x", b"[]",
                b"[[]]", b"[[1e-5e-5]]", b"[[1.0],[2.0]"):
        assert c_pass(bad) is None, bad


def test_blocks_with_non_finite_values_are_formatted_with_repr():
    table = np.array([[0.0, np.nan], [1e-5, np.inf], [2e-5, -np.inf]])
    assert csvtext.fast_rows(table) is None
    assert csvtext.csv_rows(table[:, 0], table[:, 1:]) == b"0.0,nan\n1e-05,inf\n2e-05,-inf\n"
    assert csvtext.fast_rows(table[:, :1]) is not None


def test_the_files_are_those_of_repr(tmp_path):
    r = finite_results()
    write_csv(r, tmp_path / "a.csv")
    assert (tmp_path / "a.csv").read_text() == reference_text(r)
    s = CsvStream(tmp_path / "s.csv", chunk=500)
    s.open(r.names, ("",) * len(r.names))
    for lo in range(0, len(r), 3001):
        s.append(r.time[lo:lo + 3001], r.values[lo:lo + 3001])
    s.close()
    assert (tmp_path / "s.csv").read_bytes() == (tmp_path / "a.csv").read_bytes()


@pytest.fixture
def no_formatter(monkeypatch, tmp_path):
    """``how(kind)`` takes the C formatter away: the next write tries to load it again."""
    def how(kind):
        monkeypatch.setattr(csvtext, "_formatter", {})
        monkeypatch.setenv("ROTORCOSIM_CACHE", str(tmp_path / "cache"))  # nothing compiled yet
        if kind == "no compiler":
            monkeypatch.delenv("CC", raising=False)
            monkeypatch.setenv("PATH", str(tmp_path))
        elif kind == "broken compiler":
            monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
        elif kind == "no orjson":
            monkeypatch.setitem(sys.modules, "orjson", None)
        elif kind == "another notation":  # an orjson that writes 1e-6 as 0.000001
            import orjson

            def dumps(a, option):
                return orjson.dumps(a, option=option).replace(b"1e-6", b"0.000001")
            other = types.SimpleNamespace(dumps=dumps, __version__="0.test",
                                          OPT_SERIALIZE_NUMPY=orjson.OPT_SERIALIZE_NUMPY,
                                          JSONEncodeError=orjson.JSONEncodeError)
            monkeypatch.setitem(sys.modules, "orjson", other)

    return how


@pytest.mark.parametrize("kind, reason", [
    ("no compiler", "no C compiler found for the CSV formatter"),
    ("broken compiler", "compiling the CSV formatter failed"),
    ("no orjson", "import of orjson halted"),
    ("another notation", "orjson 0.test writes numbers in a notation"),
])
def test_without_the_formatter_the_file_is_the_same(tmp_path, no_formatter, kind, reason):
    r = finite_results()
    assert csvtext.fast_rows(np.column_stack((r.time, r.values))[:8192]) is not None
    write_csv(r, tmp_path / "fast.csv")
    no_formatter(kind)
    write_csv(r, tmp_path / "slow.csv")
    assert reason in csvtext.unavailable()
    assert (tmp_path / "slow.csv").read_bytes() == (tmp_path / "fast.csv").read_bytes()
    assert (tmp_path / "slow.csv").read_text() == reference_text(r)


def test_the_library_is_compiled_once_and_keyed_by_source_flags_and_compiler(tmp_path,
                                                                           monkeypatch):
    monkeypatch.setenv("ROTORCOSIM_CACHE", str(tmp_path / "cache"))
    src = tmp_path / "k.c"
    src.write_text("int k(void) { return 1; }\n")
    flags = ("-O2", "-fPIC", "-shared")

    def build(**kw):
        return clib.library_path("k", (src,), **{"flags": flags, "purpose": "k", **kw})

    first = build()
    assert first.is_relative_to(tmp_path / "cache" / "k")
    mtime = first.stat().st_mtime_ns
    assert build() == first and first.stat().st_mtime_ns == mtime
    assert build(flags=("-O1", "-fPIC", "-shared")) != first
    other = tmp_path / "other-cc"  # another compiler (the same one behind a script)
    other.write_text(f'#!/bin/sh\nexec "{clib.compiler("k")}" "$@"\n')
    other.chmod(0o755)
    monkeypatch.setenv("CC", str(other))
    assert build() not in (first, build(flags=("-O1", "-fPIC", "-shared")))
    monkeypatch.delenv("CC")
    src.write_text("int k(void) { return 2; }\n")
    assert build() != first


def test_writing_the_csv_imports_nothing_heavy(tmp_path):
    code = ("import sys, numpy as np\n"
            "from rotorcosim.cosim.results import Results, write_csv\n"
            "from rotorcosim.cosim import csvtext\n"
            "write_csv(Results(time=np.arange(3.0), names=('a',), values=np.ones((3, 1))), "
            "sys.argv[1])\n"
            "assert csvtext.unavailable() is None, csvtext.unavailable()\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'matplotlib', "
            "'casadi', 'h5py', 'fmpy', 'dask', 'lxml'}))\n")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "r.csv")],
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    assert (tmp_path / "r.csv").read_text() == "time,a\n0.0,1.0\n1.0,1.0\n2.0,1.0\n"
