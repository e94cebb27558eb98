"""The Scenario type: one JSON form, checks against the arm, and the same run from every entry point."""

import json

import numpy as np
import pytest

import resarm_drake as rd
from resarm_drake.errors import InvalidStateError, ParameterError
from resarm_drake.planning.presets import resolve_config
from resarm_drake.planning.jobs import ra2_scenario, tree_job
from resarm_drake.planning.scenario import SETTINGS_FILE, Scenario


def test_json_round_trip_and_file(tmp_path):
    sc = Scenario("ra2", [0.1, -0.2, 0.0, 0.0], None, [(0.8, 0.0, 0.2)],
                  resolve_config("ra2", "thesis-6.9c", seed=4))
    back = Scenario.from_json(json.loads(json.dumps(sc.to_json())))
    assert back == sc
    assert back.config.preset.startswith("thesis-6.9c") and back.config.seed == 4
    assert back.obstacles[0].x == 0.8 and back.start == (0.1, -0.2, 0.0, 0.0)
    sc.save(tmp_path, {"versions": {"x": 1}})
    assert Scenario.load(tmp_path) == sc
    # a settings file of another format is refused with the file's name
    data = json.loads((tmp_path / SETTINGS_FILE).read_text())
    data["version"] = 1
    (tmp_path / SETTINGS_FILE).write_text(json.dumps(data))
    with pytest.raises(ParameterError, match=SETTINGS_FILE):
        Scenario.load(tmp_path)
    (tmp_path / SETTINGS_FILE).write_text("{not json")
    with pytest.raises(ParameterError, match="not a settings file"):
        Scenario.load(tmp_path)
    with pytest.raises(ParameterError, match="no settings.json"):
        Scenario.load(tmp_path / "missing")


def test_bad_scenarios_are_refused_before_any_work(arms):
    ra1, ra2 = arms["ra1"], arms["ra2"]
    with pytest.raises(ParameterError, match="unknown problem keys"):
        Scenario.from_json({"version": 2, "problem": {"arm": "ra2", "speed": 1},
                            "config": {}})
    with pytest.raises(ParameterError, match="numbers"):
        Scenario("ra2", start="fast")
    with pytest.raises(InvalidStateError, match="needs 4 values"):
        Scenario("ra2", start=[0.0, 0.0]).resolved(ra2)
    with pytest.raises(ParameterError, match="two-dof"):
        Scenario("ra1", obstacles=[(0.8, 0.0, 0.2)]).resolved(ra1)
    with pytest.raises(ParameterError, match="collides"):
        Scenario("ra2", obstacles=[(0.75, 0.0, 0.2)], start=[0.0, 0.0, 0.0, 0.0]).resolved(ra2)
    with pytest.raises(ParameterError, match="same"):
        Scenario("ra1", start=ra1.default_goal, goal=ra1.default_goal).resolved(ra1)
    with pytest.raises(ParameterError, match="not ra1"):
        Scenario("ra2").resolved(ra1)
    with pytest.raises(ParameterError, match="PlannerConfig"):
        Scenario("ra2", config={"seed": 1})


def test_resolved_fills_in_the_arms_defaults(arms):
    ra2 = arms["ra2"]
    sc = Scenario("ra2").resolved(ra2)
    np.testing.assert_array_equal(sc.start_array, ra2.default_start)
    np.testing.assert_array_equal(sc.goal_array, ra2.default_goal)
    assert sc.config == rd.planning.default_config("ra2")
    assert sc.resolved(ra2) == sc  # resolving is idempotent


def test_plan_takes_a_scenario_as_it_takes_the_fields():
    """plan(Scenario) and plan(arm, start, goal, obstacles, **settings) are the same run."""
    kw = dict(iterations=12, seed=2, polish=False)
    a = rd.plan("ra1", goal=[0.5, 0.0], **kw)
    b = rd.plan(Scenario("ra1", None, [0.5, 0.0], (), resolve_config("ra1", **kw)))
    for key in ("duration", "segments", "vertices", "settings", "start", "goal"):
        assert a[key] == b[key], key
    with pytest.raises(ParameterError, match="keyword settings only"):
        rd.plan(Scenario("ra1"), goal=[0.5, 0.0])


def test_a_run_folder_holds_its_scenario(tmp_path):
    out = rd.plan("ra1", iterations=8, seed=1, out_dir=tmp_path / "run")
    sc = Scenario.load(tmp_path / "run")
    assert sc.problem_json() == {k: out[k] for k in ("arm", "start", "goal", "obstacles")}
    assert sc.config.to_json() == out["settings"]


def test_tree_job_runs_a_scenario_in_json_form():
    """The benchmark's job: the same tree from the Scenario and from its JSON form."""
    sc = ra2_scenario(3, None, iterations=6, neighbors=5)
    a = tree_job(sc)
    b = tree_job(json.loads(json.dumps(sc.to_json())))
    assert a["scenario"] == b["scenario"] == Scenario.from_json(a["scenario"]).to_json()
    for key in ("best_s", "vertices", "counters", "segments"):
        assert a[key] == b[key], key
    assert a["iterations"] == 6 and a["scenario"]["config"]["polish"] is False


def test_the_library_s_errors_name_parameters_and_the_command_s_its_flags(tmp_path, capsys):
    # a missing run folder: the library names the folder, the command the flag it came by
    from resarm_drake.cli import EXIT_USAGE, main
    with pytest.raises(ParameterError) as caught:
        Scenario.load(tmp_path / "missing")
    assert "--" not in str(caught.value) and "run folder" in str(caught.value)
    assert main(["plan", "--resume", str(tmp_path / "missing")]) == EXIT_USAGE
    err = capsys.readouterr().err.strip()
    assert err.startswith("resarm: error: --resume: no settings.json") and "\n" not in err
    import resarm_drake as rd
    with pytest.raises(ParameterError, match="unknown init 'spline'") as caught:
        rd.collocate("ra1", [-0.88, 0.0], [0.88, 0.0], init="spline")
    assert "--" not in str(caught.value)
