"""The plugin's fixtures, used the way a user's own test suite would use them."""

pytest_plugins = ["pytester"]


def test_user_suite_uses_the_fixtures(pytester):
    pytester.makepyfile(
        """
        def test_rk4_period(mechval_run, mechval_store):
            record = mechval_run("pendulum", "textbook", dt=1e-3, duration=5,
                                 params={"theta0": 2.0}, options={"method": "rk4"})
            assert record.status == "ok"
            assert record.observables["period"].rel_error < 1e-10
            assert len(mechval_store.runs(sweep="pytest")) == 1

        def test_bad_input_is_a_clear_error(mechval_run):
            import pytest
            with pytest.raises(ValueError, match="dt"):
                mechval_run("pendulum", "mujoco", dt=-1.0)

        def test_euler_fails_a_tight_band(mechval_run):
            record = mechval_run("pendulum", "textbook", dt=1e-2, duration=5,
                                 options={"method": "explicit_euler"})
            assert record.observables["period"].rel_error < 1e-10
        """
    )
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    # The plugin is loaded through the installed entry point; the last test shows a
    # band that an engine misses is reported as a failure, not hidden.
    result.assert_outcomes(passed=2, failed=1)
