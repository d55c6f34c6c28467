"""The learned solvers' measuring script: its mission region is the box ``compare`` and ``run`` train in."""

import numpy as np
from pdmission_solvers.learned.measure import mission_box

from pdmission.model.loader import load_mission
from pdmission.records import MISSION_REGION_MARGIN_MM
from pdmission.studies.compare import region_box


def test_the_measured_mission_region_is_the_one_compare_draws_in():
    low, high = mission_box("missions/kyn28a.yaml", MISSION_REGION_MARGIN_MM)
    expected = region_box(load_mission("missions/kyn28a.yaml"), "mission")
    np.testing.assert_array_equal(low, expected[0])
    np.testing.assert_array_equal(high, expected[1])
    wider = mission_box("missions/kyn28a.yaml", MISSION_REGION_MARGIN_MM + 10)
    np.testing.assert_allclose(wider[1] - high, 10.0)
