"""Fixtures shared by several test modules."""
import dataclasses

import pytest

from gridnav.sim import load_scenario, simulate

#: survey_usbl cut to two 20 m lanes (about 3 minutes of simulated time).
SHORT_SURVEY = {"path.lanes": 2, "path.lane_length_m": 20.0, "dive.surface_start_s": 10.0,
                "dive.surface_end_s": 10.0}


@pytest.fixture(scope="module")
def survey():
    """survey_usbl cut to two 20 m lanes (about 3 minutes): GPS at the surface, USBL at 1 Hz, depth.
    Modules that need another ``survey`` define their own (it takes precedence)."""
    return simulate(load_scenario("survey_usbl", SHORT_SURVEY), seed=2)


@pytest.fixture(scope="module")
def no_truth(survey):
    """The same run without its truth (evaluated against withheld fixes)."""
    return dataclasses.replace(survey, truth=None, report=dict(survey.report))
