"""A property test of the whole command line: any argument vector ends with exit 0, 1 or 2, never a traceback.

Random argument vectors for every subcommand: wrong types, extreme numbers, NaN and
inf, negative values, missing files, unwritable outputs (a file used as a folder, a
path under /proc: the tests run as root, for whom a read-only mode bit is no
obstacle). Expensive valid runs are kept small (few speeds and samples, one model)
and the two heavy jobs are stubbed: ``run`` (the whole suite) and the FMU build
(``build-fmus``, and what ``crosscheck``/``simulate`` would build).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pyvalidate.cli import main
from pyvalidate.errors import FMUError

#: Values any option may receive: numbers out of every range, non-numbers, hostile paths.
HOSTILE = ["0", "1", "-1", "-5:5:3", "2", "nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "abc", "",
           "0:10:3", "0:inf:3", "10:0:3", "0:1e9:3", "0:10:1", "0:10:abc", "1:2:3:4", "afile", "afile/sub",
           "/proc/x", "/proc/x.png", "missing.toml", "notes.fmu", "out", "out.png", "x.csv", "=", "mB=",
           "mB=-3", "mB=1e300", "mB=nan", "lam=1.5", "lam_deg=90", "w=1e9", "rF=0", "phid=nan",
           "phid=1e9", "steer-pulse:1:0.1", "pulse:x:1:1", "steer-pulse:inf:0", "wcbm", "full-hands-on",
           "dask", "tcp://", "notanaddress", "99999999999999999999", "--json", "-o", "--"]

#: Per subcommand: its options (with or without a value) and positional arguments.
OPTIONS: dict[str, tuple[list[str], list[str], list[str]]] = {
    "models": ([], ["--json"], []),
    "eig": (["--model", "--set", "--design", "--speeds"], ["--json"], []),
    "indices": (["--model", "--set", "--design", "--v-max"], ["--json"], []),
    "plot eig": (["--model", "--set", "--design", "--speeds", "-o"], [], []),
    "build-fmus": (["--out", "--model"], ["--force", "--json"], []),
    "crosscheck": (["--model", "--designs", "--seed", "--speeds", "--fmu", "--map", "--fmu-dir", "--report",
                    "--workers"],
                   ["--no-build", "--json", "--force"], []),
    "simulate": (["--model", "--speed", "--set", "--design", "--initial", "--input", "--duration", "--dt",
                  "--source", "--fmu", "--map", "--fmu-dir", "--fmi-type", "--rtol", "--csv", "--plot"],
                 [], []),
    "study": (["--config", "--samples", "--models", "--seed", "--chunk-size", "--out", "--workers",
               "--scheduler"], ["--resume", "--json", "--force"], []),
    "report": ([], ["--json"], ["DIR"]),
    "run": (["--out", "--fmu-dir"], ["--quick", "--force"], []),
}

#: Cheap valid values that keep the runs that pass short.
CHEAP = {"--speeds": ["0:10:3", "1:2:2", "0:100:4"], "--samples": ["72", "0", "1e3"],
         "--chunk-size": ["24", "0"], "--duration": ["0.1", "1e9", "nan"], "--dt": ["0.01", "0", "-1"],
         "--designs": ["0", "-1", "2000"], "--models": ["wcbm", "tricycle"], "--workers": ["1", "0", "x"],
         "--source": ["engine", "both", "fmu", "bogus"], "--model": ["wcbm", "full-hands-on", "x"]}


@st.composite
def argv(draw: st.DrawFn) -> list[str]:
    command = draw(st.sampled_from(sorted(OPTIONS)))
    valued, flags, positional = OPTIONS[command]
    out = command.split()
    for _ in range(draw(st.integers(0, 4))):
        if valued and draw(st.booleans()):
            opt = draw(st.sampled_from(valued))
            pool = CHEAP.get(opt, []) + HOSTILE
            out += [opt, draw(st.sampled_from(pool))]
        elif flags:
            out.append(draw(st.sampled_from(flags)))
    if positional:
        out.append(draw(st.sampled_from(["afile", "missing", "pyvalidate-report", "study-wcbm", "/proc"])))
    if command == "study":  # bounded: one cheap model, one process, small unless the value is hostile
        out += ["--models", "wcbm", "--workers", "1", "--samples", draw(st.sampled_from(["72", "0", "x"]))]
    if command == "simulate" and "--speed" not in out:
        out += ["--speed", draw(st.sampled_from(["5", "-1", "nan", "1e9"]))]
    if command == "plot eig" and "-o" not in out:
        out += ["-o", draw(st.sampled_from(["out.png", "afile/x.png", "/proc/x.png", "x.txt"]))]
    if command == "crosscheck":
        out += ["--no-build", "--designs", "0", "--speeds", "1:2:2"]
    if draw(st.booleans()):
        out.insert(draw(st.integers(0, len(out))), "--debug")
    return out


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("cli-props")
    (d / "afile").write_text("a file\n")
    (d / "notes.fmu").write_text("not an FMU\n")
    (d / "missing.toml").unlink(missing_ok=True)
    rep = d / "pyvalidate-report"
    rep.mkdir()
    (rep / "run.json").write_text('{"models": [], "run": {}}')
    return d


def _no_build(*_args: object, **_kwargs: object) -> list[object]:
    raise FMUError("FMU build stubbed in the property test")


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(args=argv())
def test_any_argument_vector_ends_with_0_1_or_2_and_no_traceback(args, folder, capsys):
    import pyvalidate.fmu.build as build
    import pyvalidate.suite as report

    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(folder)
        mp.setattr(build, "build_fmus", _no_build)
        mp.setattr(report, "run_suite", lambda *a, **k: 0)
        try:
            code = main(args)
        except SystemExit as exc:  # --help, --version
            code = exc.code
    _, err = capsys.readouterr()
    assert code in (0, 1, 2), (args, code, err)
    assert "internal error" not in err, (args, err)
    if "--debug" not in args:
        assert "Traceback" not in err, (args, err)
    if code == 2 and "--debug" not in args:
        assert err.strip().count("\n") == 0 and err.startswith("pyvalidate: error: "), (args, err)


def _parameter_names() -> list[str]:
    from pyvalidate.parameters import ParameterSet

    return list(ParameterSet.names())


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(["indices", "eig"]),
       model=st.sampled_from(["wcbm", "wcbm-cfa", "full-hands-off", "full-hands-on"]),
       name=st.sampled_from(_parameter_names()),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.sampled_from([0.0, -0.0, 1e-300, 1e-12, 1e4, 1e5, 1e12, 99.999, 1e9])),
       design=st.sampled_from(["rF", "rR", "mH", "xB", "zB", "w", "c", "lam_deg"]),
       design_value=st.one_of(st.floats(-1e3, 1e3), st.sampled_from([89.999, -89.999, 1e-9, 0.0])))
def test_any_parameter_value_ends_cleanly(command, model, name, value, design, design_value, capsys):
    args = [command, "--model", model, "--set", f"{name}={value!r}", "--design", f"{design}={design_value!r}"]
    if command == "eig":
        args += ["--speeds", "0.2:10:3"]
    code = main(args)
    _, err = capsys.readouterr()
    assert code in (0, 1, 2), (args, err)
    assert "internal error" not in err and "Traceback" not in err, (args, err)
    if code == 2:
        assert err.strip().count("\n") == 0, (args, err)
