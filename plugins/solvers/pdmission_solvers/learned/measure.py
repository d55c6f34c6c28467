"""Train each estimator with its default settings and report time and test-split positioning error.

    python -m pdmission_solvers.learned.measure [--seeds 0 1 2] [--data-seed 0]

The data are the paper's (10,000 LHS samples, 3,000 drawn, 70/15/15); the test split is only ever
evaluated, never used for training, early stopping or choosing settings.
"""

from __future__ import annotations

import argparse

import numpy as np

from pdmission import paper_arm

from .data import make_dataset
from .estimators import BPRegressor, PSOBPRegressor, STPSOBPRegressor


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="random_state of each training")
    parser.add_argument("--data-seed", type=int, default=0)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    arm = paper_arm()
    data = make_dataset(arm, seed=args.data_seed)
    print(f"data seed {args.data_seed}: train {len(data.x_train)}, validation {len(data.x_val)}, "
          f"test {len(data.x_test)}")
    print(f"{'estimator':<18}{'seed':>5}{'fit s':>8}{'steps':>7}{'val mean':>10}{'test mean':>11}"
          f"{'test median':>13}{'test p90':>10}{'test max':>10}  (mm)")
    for cls in (BPRegressor, PSOBPRegressor, STPSOBPRegressor):
        rows = []
        for seed in args.seeds:
            model = cls(random_state=seed, device=args.device).fit_dataset(data, arm)
            error = model.positioning_error(data.x_test)
            rows.append((model.fit_time_, error.mean(), np.median(error)))
            print(f"{cls.__name__:<18}{seed:>5}{model.fit_time_:>8.1f}{model.n_iter_:>7}{model.val_error_:>10.1f}"
                  f"{error.mean():>11.1f}{np.median(error):>13.1f}{np.percentile(error, 90):>10.1f}"
                  f"{error.max():>10.1f}")
        t, m, med = np.mean(rows, axis=0)
        print(f"{cls.__name__ + ' mean':<23}{t:>8.1f}{'':>17}{m:>11.1f}{med:>13.1f}")


if __name__ == "__main__":
    main()
