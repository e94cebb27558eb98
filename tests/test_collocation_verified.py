"""rd.collocate verifies its answer as plan does (the library does what ``resarm collocate``
prints)."""

import numpy as np

import resarm_drake as rd
from resarm_drake.steering.verify import check_segments


def test_collocate_returns_a_verified_bang_bang_path_on_the_plant():
    arm = rd.load_arm("ra1")
    res = rd.collocate(arm, [-0.88, 0.0], [0.88, 0.0], knots=31)
    assert res.success and res.verified, res.verification
    # the verified path, re-checked here on the plant on its own
    check = check_segments(arm, np.array([-0.88, 0.0]), np.array([0.88, 0.0]),
                           res.verified_segments, 1e-5)
    assert check.verified
    assert abs(sum(d for _, d in res.verified_segments) - res.verified_duration) < 1e-12
    assert res.verification_json()["verified_duration"] == res.verified_duration


def test_collocate_without_the_check_says_so():
    res = rd.collocate("ra1", [-0.88, 0.0], [0.88, 0.0], knots=11, check=False)
    assert not res.verified and res.verification == "not checked"
    assert res.verification_json() == {"verified": False, "verification": "not checked"}


def test_optimal_is_what_the_command_prints(capsys):
    """rd.optimal's record is resarm optimal's JSON (the command adds its start-up time)."""
    import json
    from resarm_drake.cli import main
    answer = rd.optimal("ra1", [-0.5, 0.0], [0.7, 0.0])
    assert answer.success and answer.verified
    assert main(["optimal", "--arm", "ra1", "--start", "-0.5", "0", "--goal", "0.7", "0",
                 "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    mine = answer.to_json(rd.load_arm("ra1"))
    for key in ("status", "duration", "segments", "verified", "resim_goal_error",
                "necessary_conditions", "switch_times"):
        assert printed[key] == mine[key], key


def test_optimal_refuses_bad_input_with_typed_errors():
    import pytest
    with pytest.raises(rd.ParameterError, match="two-dof"):
        rd.optimal("ra1", all_optima=True)
    with pytest.raises(rd.InvalidStateError):
        rd.optimal("ra1", [5.0, 0.0], [0.0, 0.0])
