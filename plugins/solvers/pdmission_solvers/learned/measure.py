"""Train each estimator, with and without its fine-tune, over seeds and regions; report test-split errors.

    python -m pdmission_solvers.learned.measure [--seeds 0 1 2] [--data-seed 0] [--finetune-epochs 600 0]
        [--regions workspace mission] [--mission missions/kyn28a.yaml] [--estimators bp pso-bp stpso-bp]

The data are the paper's (10,000 LHS samples, 3,000 drawn, 70/15/15), over the whole workspace or in the box
around a mission's targets (region ``mission``, the box ``run`` trains in by default); the test split is
only ever evaluated, never used for training, early stopping or choosing settings. ``--finetune-epochs 0``
leaves out the shared Levenberg–Marquardt phase, so each method is measured on what its own phase reaches.
Each row gives the validation error at the start and end of each phase; each group ends with the mean and
the standard deviation over the seeds.
"""

from __future__ import annotations

import argparse

import numpy as np

from pdmission import paper_arm

from .data import make_dataset
from .estimators import BPRegressor, PSOBPRegressor, STPSOBPRegressor

ESTIMATORS = {"bp": BPRegressor, "pso-bp": PSOBPRegressor, "stpso-bp": STPSOBPRegressor}
PAPER_TOLERANCE_MM = 15.0


def mission_box(path: str, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The box around a mission's targets in their stations' frames, grown by ``margin`` mm (region ``mission``)."""
    from pdmission.model.frames import mission_points_base
    from pdmission.model.loader import load_mission

    points = mission_points_base(load_mission(path))
    return points.min(axis=0) - margin, points.max(axis=0) + margin


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="random_state of each training")
    parser.add_argument("--data-seed", type=int, default=0)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--finetune-epochs", type=int, nargs="+", default=[600], help="each value a variant; 0: none")
    parser.add_argument("--regions", nargs="+", choices=["workspace", "mission"], default=["workspace"])
    parser.add_argument("--mission", default="missions/kyn28a.yaml", help="the mission whose box region mission is")
    parser.add_argument("--margin", type=float, default=50.0, help="mm around the mission's targets")
    parser.add_argument("--estimators", nargs="+", choices=list(ESTIMATORS), default=list(ESTIMATORS))
    args = parser.parse_args(argv)
    arm = paper_arm()
    print(f"{'region':<10}{'estimator':<10}{'finetune':>9}{'seed':>5}{'fit s':>7}  {'validation by phase':<34}"
          f"{'test mean':>10}{'median':>8}{'≤ 15 mm':>9}  (mm)")
    for region in args.regions:
        box = mission_box(args.mission, args.margin) if region == "mission" else None
        data = make_dataset(arm, seed=args.data_seed, box=box)
        for name in args.estimators:
            for epochs in args.finetune_epochs:
                rows = []
                for seed in args.seeds:
                    model = ESTIMATORS[name](random_state=seed, device=args.device, finetune_epochs=epochs)
                    model.fit_dataset(data, arm)
                    error = model.positioning_error(data.x_test)
                    phases = ", ".join(f"{p} {a:.0f} → {b:.1f}" for p, a, b in model.phase_contributions())
                    within = float((error <= PAPER_TOLERANCE_MM).mean())
                    rows.append((error.mean(), np.median(error), within))
                    print(f"{region:<10}{name:<10}{epochs:>9}{seed:>5}{model.fit_time_:>7.0f}  {phases:<34}"
                          f"{error.mean():>10.1f}{np.median(error):>8.1f}{100 * within:>8.0f} %", flush=True)
                mean, median, within = np.mean(rows, axis=0)
                spread = np.std([r[0] for r in rows])
                print(f"{region:<10}{name:<10}{epochs:>9}{'all':>5}{'':>7}  {'mean ± sd over the seeds':<34}"
                      f"{mean:>6.1f} ± {spread:<4.1f}{median:>7.1f}{100 * within:>8.0f} %", flush=True)


if __name__ == "__main__":
    main()
