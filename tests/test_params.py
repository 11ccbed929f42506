"""Parameter and scenario files: loading, validation, and the messages bad input gets."""
from __future__ import annotations


import pytest

from scbw_core.params import ParamError, load_params, load_scenario
from scbw_core.schema import SCHEMA

from conftest import ROOT, run_cli


def test_base_file_has_every_key_and_paper_values(params):
    for section, specs in SCHEMA.items():
        for key in specs:
            getattr(getattr(params, section), key)
    # a few Appendix C values, spot-checked against the paper
    assert params.pattern_generator.f_PG == 1.3 and params.pattern_generator.m_PG == 1.2
    assert list(params.cerebrocerebellum.W_C) == [0, 0, 2, -5, 6, -1, 3, -1, -3]
    assert list(params.delays.T_pr * 1000) == pytest.approx([20, 17.5, 15])
    assert list((params.delays.T_spr + params.delays.T_sp + params.delays.T_pr) * 1000) == pytest.approx([80, 70, 60])
    assert params.ground.K_gy == 30000 and params.ground.mu_s == 1.2


def write(tmp_path, text, name="scenario.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, key, expected", [
    ("[pattern_generator]\nf_pg = 1.3\n", "pattern_generator.f_pg", "did you mean 'f_PG'"),
    ("[pattern_generatr]\nf_PG = 1.3\n", "pattern_generatr", "did you mean 'pattern_generator'"),
    ('[pattern_generator]\nf_PG = "fast"\n', "pattern_generator.f_PG", "expected a number"),
    ("[ground]\nmu_s = -1.0\n", "ground.mu_s", "expected a number >= 0"),
    ("[delays]\nT_pr = [0.02, 0.0175]\n", "delays.T_pr", "expected a list of 3 numbers"),
    ("[delays]\nT_pr = [0.02, 0.0175, 0.0151]\n", "delays.T_pr[2]", "whole multiple of simulation.dt"),
    ("[simulation]\ndt = nan\n", "simulation.dt", "expected a number"),
    ("[muscles]\nact_length = [0.3, 0.3]\n", "muscles.act_length", "expected a list of 9 numbers"),
    ("[reflex]\nW_reflex_rho = 1.0\n", "reflex.W_reflex_rho", "expected a number > pattern_generator.m_PG"),
    ("bogus_key = 1\n", "bogus_key", "unknown top-level key"),
])
def test_bad_scenario_values_name_file_key_and_expectation(tmp_path, text, key, expected):
    path = write(tmp_path, text)
    with pytest.raises(ParamError) as err:
        load_scenario(str(path))
    msg = str(err.value)
    assert str(path) in msg and key in msg and expected in msg


def test_unparsable_file(tmp_path):
    path = write(tmp_path, "[ground\nK_gy = 3\n")
    with pytest.raises(ParamError, match="not valid TOML"):
        load_scenario(str(path))


def test_base_file_missing_key_is_named(tmp_path):
    text = (ROOT / "params" / "scbw.toml").read_text().replace("mu_k = 0.6", "")
    path = write(tmp_path, text, "base.toml")
    with pytest.raises(ParamError, match=r"missing key 'ground.mu_k'"):
        load_params(path)


def test_scenario_overrides_and_free_table(tmp_path):
    path = write(tmp_path, '[vestibulospinal]\ntheta_tr_ref = 0.7\n[free]\n"muscles.Theta_eq[1]" = [-0.5, 0.0]\n')
    p = load_scenario(str(path))
    assert p.vestibulospinal.theta_tr_ref == 0.7
    assert p.free == {"muscles.Theta_eq[1]": (-0.5, 0.0)}
    with pytest.raises(ParamError, match="must name a single number"):
        load_scenario(str(write(tmp_path, '[free]\n"muscles.Theta_eq" = [0, 1]\n', "b.toml")))


def test_unknown_scenario_name_lists_known_ones():
    with pytest.raises(ParamError, match="known scenarios: .*normal_walking"):
        load_scenario("normal_walkin")


def assert_clean_failure(proc, *fragments):
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    for f in fragments:
        assert f in proc.stderr, proc.stderr
    assert proc.stdout == ""        # nothing ran, nothing was reported


@pytest.mark.parametrize("text, fragments", [
    ("[ground]\nmu_kk = 0.6\n", ["ground.mu_kk"]),
    ("[ground]\nmu_k = true\n", ["ground.mu_k", "expected a number"]),
    ("[knee_lock]\nK_k = -5.0\n", ["knee_lock.K_k", ">= 0"]),
    ("this is = not [toml\n", ["not valid TOML"]),
])
def test_cli_rejects_bad_scenario_file_before_simulating(tmp_path, text, fragments):
    path = write(tmp_path, text)
    summary = tmp_path / "summary.json"
    proc = run_cli("run", path, "--headless", "--duration", "5", "--summary", summary, timeout=120)
    assert_clean_failure(proc, str(path), *fragments)
    assert not summary.exists()


@pytest.mark.parametrize("args, fragment", [
    (["--duration", "-3"], "--duration"),
    (["--duration", "abc"], "--duration"),
    (["--summary", "/no/such/dir/s.json"], "--summary"),
])
def test_cli_rejects_bad_command_line_values(args, fragment):
    proc = run_cli("run", "normal_walking", "--headless", *args, timeout=120)
    assert_clean_failure(proc, fragment)
    assert proc.returncode == 2


def test_every_command_prints_its_help():
    """Each command's --help is formatted by argparse, which reads a lone % in a help text as a format
    (until 2026-12-20 `scbw tune --help` ended in a TypeError traceback)."""
    import argparse

    from scbw_bringup.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert {"run", "bench", "pulse", "replay", "report", "tune", "sweep", "stability",
            "convergence"} <= set(commands)
    assert "scbw" in parser.format_help()
    for name, sub in commands.items():
        assert sub.format_help().startswith("usage: scbw " + name), name


def test_cli_unknown_scenario():
    proc = run_cli("run", "no_such_scenario", "--headless", timeout=120)
    assert_clean_failure(proc, "unknown scenario 'no_such_scenario'", "normal_walking")


@pytest.mark.parametrize("command, args, fragment", [
    ("stability", ["--coordinate", "trunk"], "--coordinate: unknown 'trunk'"),
    ("stability", ["--cycles", "1"], "--cycles: expected a whole number >= 2"),
    ("stability", ["--eps", "0"], "argument --eps: expected a number > 0"),
    ("convergence", ["--halvings", "0"], "argument --halvings: expected a whole number > 0"),
    ("convergence", ["--duration", "0"], "argument --duration: expected a number > 0"),
    ("convergence", ["--duration", "abc"], "argument --duration: expected a number"),
    ("convergence", ["--local", "--duration", "2"], "--duration: not with --local"),
    ("convergence", ["--points", "3"], "--points: only with --local"),
    ("convergence", ["--local", "--horizon", "0"], "argument --horizon: expected a number > 0"),
    ("run", ["--headless", "--change", "abc", "vestibulospinal.output_scale=0"], "--change: expected a time in seconds"),
    ("run", ["--headless", "--duration", "2", "--change", "3", "vestibulospinal.output_scale=0"],
     "between 0 and the run's 2 s, got '3'"),
    ("run", ["--headless", "--change", "1", "delays.T_sp[0]=0.02"], "delays.T_sp[0]: cannot change during a run"),
    ("run", ["--headless", "--change", "1", "cerebrocerebellum.W_Cx=0"], "unknown key 'cerebrocerebellum.W_Cx'"),
    ("run", ["--headless", "--change", "1", "vestibulospinal.output_scale=-1"], "vestibulospinal.output_scale"),
    ("run", ["--headless", "--change", "1", "vestibulospinal.output_scale=1,2"], "expected one value, KEY=V"),
    ("run", ["--change", "1", "vestibulospinal.output_scale=0"], "--change needs --headless"),
    ("run", ["--headless", "--change", "1", "vestibulospinal.output_scale"], "expected KEY=V, one number"),
    ("run", ["--headless", "--change", "1", "vestibulospinal.output_scale=0", "--change", "1",
             "vestibulospinal.output_scale=1"], "'vestibulospinal.output_scale' is changed twice at 1 s"),
    ("run", ["--headless", "--pulse", "punch@3"], "with PRESET one of kick, step_over"),
    ("run", ["--headless", "--pulse", "kick"], "T a time in seconds"),
    ("run", ["--pulse", "kick@3"], "--pulse needs --headless"),
    ("run", ["--headless", "--pulse", "kick@3", "--change", "3.5", "vestibulospinal.output_scale=0"],
     "may come while the pulse is on its way"),
    ("tune", ["--popsize", "1"], "--popsize: expected a whole number >= 2"),
    ("tune", ["--sigma", "5"], "--sigma: expected a number in (0, 1]"),
])
def test_commands_reject_bad_command_line_values(command, args, fragment):
    proc = run_cli(command, "normal_walking", *args, timeout=120)
    assert_clean_failure(proc, fragment)
    assert proc.returncode == 2


@pytest.mark.parametrize("args, fragment", [
    (["muscles.act_length[5]"], "'muscles.act_length[5]': expected KEY=V1,V2,..."),
    (["muscles.act_lenght[5]=0.2"], "unknown key 'muscles.act_lenght'"),
    (["muscles.act_length[5]=0.2,abc"], "'muscles.act_length[5]': 'abc' is not a number"),
    (["muscles.act_length[12]=0.2"], "index 12 out of range"),
    (["ground.mu_k=-1"], "ground.mu_k"),
    (["ground.mu_k=0.5", "ground.mu_k=0.6"], "a key is given twice: ground.mu_k"),
    (["ground.mu_k=0.5", "--duration", "0"], "--duration"),
    (["ground.mu_k=0.5", "--factors", "2"], "--factors set the steps of --free"),
])
def test_sweep_rejects_bad_command_line_values(args, fragment):
    proc = run_cli("sweep", "normal_walking", *args, timeout=120)
    assert_clean_failure(proc, fragment)
    assert proc.returncode == 2


def test_every_shipped_scenario_and_tuning_file_loads():
    from conftest import ROOT

    files = sorted((ROOT / "scenarios").rglob("*.toml"))
    assert any(f.parent.name == "tuning" for f in files)
    for f in files:
        p = load_scenario(str(f))
        if f.name.startswith("tune_") or f.parent.name == "tuning":
            assert p.free, f                  # a tuning file says what it tunes


def test_a_scenario_extends_another(tmp_path):
    """`extends = "SCENARIO"`: another scenario's values (its base file's under them), a few keys on
    top, its duration unless given; a loop of extends, or base with extends, is refused."""
    child = write(tmp_path, 'name = "child"\nextends = "normal_walking"\n[ball]\nenabled = true\nx = 3.0\n', "child.toml")
    c, n = load_scenario(str(child)), load_scenario("normal_walking")
    a, b = c.as_dict(), n.as_dict()
    assert [(s, k) for s in a for k in a[s] if a[s][k] != b[s][k]] == [("ball", "enabled"), ("ball", "x")]
    assert c.duration_s == n.duration_s and c.scenario_name == "child" and c.source_files[-1] == str(child)
    grandchild = write(tmp_path, 'extends = "child.toml"\nduration_s = 5.0\n[ball]\nx = 4.0\n', "grandchild.toml")
    g = load_scenario(str(grandchild))
    assert g.ball.enabled is True and g.ball.x == 4.0 and g.duration_s == 5.0
    loop = write(tmp_path, 'extends = "loop.toml"\n', "loop.toml")
    with pytest.raises(ParamError, match="comes back to this file"):
        load_scenario(str(loop))
    both = write(tmp_path, 'extends = "normal_walking"\nbase = "../params/scbw.toml"\n', "both.toml")
    with pytest.raises(ParamError, match="'base' or 'extends', not both"):
        load_scenario(str(both))
    missing = write(tmp_path, 'extends = "no_such_walk"\n', "missing.toml")
    with pytest.raises(ParamError, match="missing.toml: key 'extends': unknown scenario 'no_such_walk'"):
        load_scenario(str(missing))


def test_an_extended_scenario_keeps_its_parents_free_table_and_reads_files_next_to_it(tmp_path):
    parent = write(tmp_path, 'name = "p"\n[free]\n"cerebrocerebellum.output_scale" = [1.0, 20.0]\n', "parent.toml")
    kept = write(tmp_path, 'extends = "parent.toml"\n[ball]\nenabled = true\n', "kept.toml")
    own = write(tmp_path, 'extends = "parent.toml"\n[free]\n"ball.x" = [0.0, 5.0]\n', "own.toml")
    assert dict(load_scenario(str(kept)).free) == {"cerebrocerebellum.output_scale": (1.0, 20.0)}
    assert dict(load_scenario(str(own)).free) == {"ball.x": (0.0, 5.0)}
    elsewhere = write(tmp_path, 'extends = "no_such.toml"\n', "elsewhere.toml")
    with pytest.raises(ParamError, match="elsewhere.toml: key 'extends': no scenario file"):
        load_scenario(str(elsewhere))
    assert parent.exists()
