"""What the three learned-IK estimators share: settings (one pydantic model, :mod:`.settings`), device and
thread choice, input checks, several starts, fine-tuning, prediction, and a state of plain tensors and
numbers for caching."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any, ClassVar

import numpy as np
import torch

from pdmission import Arm

from . import gradient, levenberg, losses
from .gradient import Progress
from .network import Network
from .settings import TrainingSettings
from .torch_arm import TorchArm

STATE_FORMAT = "pdmission-learned-ik"
STATE_VERSION = 2
DTYPE = torch.float32
"""Training precision. Prediction runs in float64 on the CPU, from the same (float32) weights."""


def resolve_device(device: str | torch.device) -> torch.device:
    """The torch device for ``device`` ("cpu", "cuda", "cuda:1", …), or a ValueError saying why not."""
    try:
        resolved = torch.device(device)
    except (RuntimeError, TypeError):
        raise ValueError(f"unknown device {device!r}: use 'cpu' or 'cuda'") from None
    if resolved.type == "cuda" and not torch.cuda.is_available():
        raise ValueError("CUDA was asked for but is not available")
    if resolved.type not in ("cpu", "cuda"):
        raise ValueError(f"unsupported device {device!r}: use 'cpu' or 'cuda'")
    return resolved


@contextlib.contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    """Run with ``n`` intra-op threads and restore the previous number afterwards (None: leave it)."""
    if n is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _points(x: Any, name: str) -> np.ndarray:
    x = np.array(x, dtype=float)  # a copy: the caller's array may be read-only (a Dataset's are)
    if x.ndim != 2 or x.shape[1] != 3 or len(x) == 0:
        raise ValueError(f"{name} must have shape (N, 3) with N ≥ 1 (positions in mm), got {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{name} contains NaN or infinite values")
    return x


def _joints(q: Any, n_rows: int, arm: Arm, name: str) -> np.ndarray:
    q = np.array(q, dtype=float)
    if q.shape != (n_rows, arm.n_joints):
        raise ValueError(f"{name} must have shape ({n_rows}, {arm.n_joints}) (radians), got {q.shape}")
    if not np.isfinite(q).all():
        raise ValueError(f"{name} contains NaN or infinite values")
    return q


class LearnedIKEstimator:
    """Base of the learned inverse-kinematics regressors: positions (N, 3) mm → joint vectors (N, n) rad.

    Built from its :attr:`Settings` model (``BPRegressor(BPSettings(max_epochs=100))``), or from keywords
    that model checks (``BPRegressor(max_epochs=100)``), plus ``random_state`` and ``device``; a bad
    setting is a ValueError naming it, raised at construction. Learned state ends in ``_``:

    - ``params_``: (n_params,) float32 CPU tensor, the trained network's weights and biases;
    - ``network_``: its :class:`Network` (shape and input/output scaling), ``arm_``: the arm;
    - ``history_``: (steps + 1,) validation mean positioning error, mm, of the best of the starts current
      at each step (entry 0: before training), over all phases in order;
    - ``loss_curve_``: (steps,) the training objective at each step (units per phase, see the class);
    - ``phases_``: list of (phase name, first step, last step + 1) slices of ``loss_curve_`` and of
      ``history_[1:]``;
    - ``n_iter_``: steps run in total; ``fit_time_``: seconds; ``val_error_``: the validation mean
      positioning error of the returned model, mm.

    Every estimator ends with the same phase, ``finetune``: the training positioning error through the
    differentiable FK, fitted by Levenberg–Marquardt (:mod:`.levenberg`, MATLAB's ``trainlm``) or Adam,
    for ``starts`` networks side by side, early-stopped on the validation error; the start with the
    lowest validation error is kept (``finetune_epochs: 0`` skips it and keeps the best start the
    method's own phase left).
    """

    Settings: ClassVar[type[TrainingSettings]] = TrainingSettings
    phases: ClassVar[tuple[str, ...]] = ()
    registry: ClassVar[dict[str, type[LearnedIKEstimator]]] = {}
    """Every estimator class by name, filled as the classes are defined (:mod:`.estimators`): a saved state
    names its class, and :meth:`from_state` finds it here without this module importing the estimators."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        LearnedIKEstimator.registry[cls.__name__] = cls

    def __init__(
        self, settings: TrainingSettings | None = None, *, random_state: int = 0, device: str = "cpu", **overrides: Any
    ) -> None:
        if settings is not None and not isinstance(settings, self.Settings):
            raise TypeError(f"{type(self).__name__} takes {self.Settings.__name__}, got {type(settings).__name__}")
        base = settings.model_dump() if settings is not None else {}
        self.settings = self.Settings.model_validate({**base, **overrides})
        if isinstance(random_state, bool) or not isinstance(random_state, (int, np.integer)):
            raise ValueError(f"random_state must be an integer, got {random_state!r}")
        self.random_state = int(random_state)
        resolve_device(device)
        self.device = device

    def get_params(self) -> dict[str, Any]:
        """Every setting, ``random_state`` and ``device``: what the model depends on besides its data."""
        return {**self.settings.model_dump(), "random_state": self.random_state, "device": self.device}

    def __repr__(self) -> str:
        default = self.Settings().model_dump()
        changed = [f"{k}={v!r}" for k, v in self.settings.model_dump().items() if default[k] != v]
        return f"{type(self).__name__}({', '.join([*changed, f'random_state={self.random_state}'])})"

    def phase_contributions(self) -> list[tuple[str, float, float]]:
        """Per phase: (name, validation error before it, best validation error by its end), mm."""
        self._check_fitted()
        return [
            (name, float(self.history_[start]), float(self.history_[: stop + 1].min()))
            for name, start, stop in self.phases_
        ]

    # -- fitting --------------------------------------------------------------------------------------

    def fit(
        self,
        x_train: Any,
        q_train: Any,
        x_val: Any,
        q_val: Any,
        arm: Arm,
        *,
        progress: Progress | None = None,
    ) -> LearnedIKEstimator:
        """Train on positions ``x_train`` (N, 3) mm with joint labels ``q_train`` (N, n) rad, early-stopping
        on ``x_val``/``q_val``; ``arm`` gives the joint ranges and the forward kinematics. Returns self.

        The swarm estimators do not use the joint labels (their objective is the positioning error), but
        take them for one signature.
        """
        if not isinstance(arm, Arm):
            raise TypeError(f"arm must be a pdmission Arm, got {type(arm).__name__}")
        x_train = _points(x_train, "x_train")
        x_val = _points(x_val, "x_val")
        q_train = _joints(q_train, len(x_train), arm, "q_train")
        q_val = _joints(q_val, len(x_val), arm, "q_val")
        device = resolve_device(self.device)
        with torch_threads(self.settings.n_threads):
            started = time.perf_counter()
            network = Network.for_data(arm, x_train, hidden=self.settings.hidden)
            tensors = {
                name: torch.as_tensor(value, dtype=DTYPE, device=device)
                for name, value in (("x_train", x_train), ("q_train", q_train), ("x_val", x_val))
            }
            generator = torch.Generator().manual_seed(int(self.random_state))
            run = _Run(network, TorchArm(arm, device=device, dtype=DTYPE), tensors, generator, progress)
            params = run.keep_best(self._finetune(run, self._fit(run)))
            self.fit_time_ = time.perf_counter() - started
        self.arm_ = arm
        self.network_ = network
        self.params_ = params.detach().reshape(-1).to("cpu", DTYPE).clone()
        self.history_ = np.asarray(run.history, dtype=float)
        self.loss_curve_ = np.asarray(run.losses, dtype=float)
        self.phases_ = list(run.phases)
        self.n_iter_ = len(run.losses)
        self.val_error_ = float(self.positioning_error(x_val).mean())
        return self

    def fit_dataset(self, dataset: Any, arm: Arm, *, progress: Progress | None = None) -> LearnedIKEstimator:
        """:meth:`fit` on a :class:`~.data.Dataset`'s training and validation parts (the test part is unused)."""
        return self.fit(dataset.x_train, dataset.q_train, dataset.x_val, dataset.q_val, arm, progress=progress)

    def _fit(self, run: _Run) -> torch.Tensor:
        """The method's own phases; record steps in ``run``; return (starts, n_params) parameters."""
        raise NotImplementedError

    def _finetune(self, run: _Run, starts: torch.Tensor) -> torch.Tensor:
        """The shared last phase: every start fine-tuned on the positioning error (each keeps its best epoch,
        so it never ends worse than it began)."""
        s = self.settings
        if s.finetune_epochs == 0:
            return starts
        if s.finetune == "adam":
            return run.gradient_phase(
                "finetune", starts, lambda p: losses.positioning_mse(run.network, run.arm, p, run.x_train),
                learning_rate=s.learning_rate, epochs=s.finetune_epochs, patience=s.finetune_patience,
            )  # fmt: skip
        result = levenberg.train(
            starts, run.network, run.arm.arm, run.x_train, run.x_val,
            max_iterations=s.finetune_epochs, patience=s.finetune_patience, phase="finetune",
            halving=s.finetune_halving, margin=s.finetune_margin, progress=run.progress,
        )  # fmt: skip
        run.record_phase("finetune", result.history, result.losses)
        return result.params

    # -- prediction -----------------------------------------------------------------------------------

    def _check_fitted(self) -> None:
        if not hasattr(self, "params_"):
            raise RuntimeError(f"this {type(self).__name__} is not fitted yet: call fit() or from_state() first")

    def predict(self, x: Any) -> np.ndarray:
        """Joint vectors (N, n), radians, inside the joint limits, for positions ``x`` (N, 3) mm.

        Runs in float64 on the CPU (whatever device trained the model), so it is the same everywhere.
        """
        self._check_fitted()
        x = _points(np.atleast_2d(np.asarray(x, dtype=float)), "x")
        with torch.no_grad():
            q = self.network_.forward(
                self.params_.to(torch.float64).unsqueeze(0), torch.as_tensor(x, dtype=torch.float64)
            )[0].numpy()
        return np.clip(q, self.arm_.lower, self.arm_.upper)

    def positioning_error(self, x: Any) -> np.ndarray:
        """(N,) distance ΔL (Eq. 17), mm, from FK(predict(x)) to each position of ``x``."""
        x = _points(np.atleast_2d(np.asarray(x, dtype=float)), "x")
        return np.linalg.norm(self.arm_.fk(self.predict(x)) - x, axis=-1)

    # -- state ----------------------------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """The fitted model as plain tensors, numbers, strings, lists and dicts (``torch.save`` it, and
        ``torch.load(..., weights_only=True)`` it back); :meth:`from_state` rebuilds the estimator."""
        self._check_fitted()
        return {
            "format": STATE_FORMAT,
            "version": STATE_VERSION,
            "estimator": type(self).__name__,
            "settings": self.get_params(),
            "arm": self.arm_.model_dump(mode="json"),
            "network": self.network_.to_state(),
            "params": self.params_.clone(),
            "history": torch.as_tensor(self.history_, dtype=torch.float64),
            "loss_curve": torch.as_tensor(self.loss_curve_, dtype=torch.float64),
            "phases": [[name, int(a), int(b)] for name, a, b in self.phases_],
            "fit_time": float(self.fit_time_),
            "val_error": float(self.val_error_),
            "extra": self._extra_state(),
        }

    def _extra_state(self) -> dict[str, Any]:
        return {}

    def _load_extra_state(self, extra: dict[str, Any]) -> None:
        pass

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> LearnedIKEstimator:
        """A fitted estimator from :meth:`state_dict`'s output. Called on the base class, it picks the
        estimator class the state names; on a subclass, the state must name that class.
        Raises ValueError for a state that is not one of ours, or of another version or shape."""
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError("not a pdmission learned-IK state")
        if state.get("version") != STATE_VERSION:
            raise ValueError(f"learned-IK state version {state.get('version')!r}, expected {STATE_VERSION}")
        name = state.get("estimator")
        target = LearnedIKEstimator.registry.get(name)
        if target is None or (cls is not LearnedIKEstimator and target is not cls):
            raise ValueError(f"the state holds a {name!r}, not a {cls.__name__}")
        try:
            model = target(**state["settings"])  # random_state and device are among them
            model.arm_ = Arm.model_validate(state["arm"])
            model.network_ = Network.from_state(state["network"])
            params = torch.as_tensor(state["params"], dtype=DTYPE).reshape(-1).clone()
            if params.numel() != model.network_.n_params or model.network_.n_joints != model.arm_.n_joints:
                raise ValueError("the parameters do not fit the network and arm they are stored with")
            model.params_ = params
            model.history_ = torch.as_tensor(state["history"]).numpy().astype(float)
            model.loss_curve_ = torch.as_tensor(state["loss_curve"]).numpy().astype(float)
            model.phases_ = [(str(n), int(a), int(b)) for n, a, b in state["phases"]]
            model.n_iter_ = len(model.loss_curve_)
            model.fit_time_ = float(state["fit_time"])
            model.val_error_ = float(state["val_error"])
            model._load_extra_state(state.get("extra", {}))
        except (KeyError, TypeError) as error:
            raise ValueError(f"incomplete learned-IK state: {error}") from None
        return model


class _Run:
    """One fit's data, helpers and records, shared by the phases of an estimator's training."""

    def __init__(
        self,
        network: Network,
        arm: TorchArm,
        data: dict[str, torch.Tensor],
        generator: torch.Generator,
        progress: Progress | None,
    ) -> None:
        self.network, self.arm, self.generator, self.progress = network, arm, generator, progress
        self.x_train, self.q_train = data["x_train"], data["q_train"]
        self.x_val = data["x_val"]  # validation is by positioning error, so its joint labels are only checked
        self.history: list[float] = []
        self.losses: list[float] = []
        self.state: dict[str, Any] = {}
        """An estimator's own per-fit state (kept here, not on the estimator, so a fit leaves none behind)."""
        self.phases: list[tuple[str, int, int]] = []

    def val_error(self, params: torch.Tensor) -> torch.Tensor:
        """Mean validation positioning error, mm, of each of P networks (P,)."""
        return losses.mean_positioning_error(self.network, self.arm, params, self.x_val)

    def keep_best(self, params: torch.Tensor) -> torch.Tensor:
        """The (1, n_params) row of ``params`` with the lowest validation error."""
        with torch.no_grad():
            i = int(torch.argmin(self.val_error(params)))
        return params[i : i + 1]

    def gradient_phase(
        self, name: str, start: torch.Tensor, loss, *, learning_rate: float, epochs: int, patience: int
    ) -> torch.Tensor:
        """Adam on ``loss`` ((S,) from (S, n_params)) from the S rows of ``start``, early-stopped on the
        validation error and recorded as phase ``name``; each row's parameters at its best epoch."""
        result = gradient.train(
            start,
            loss=loss,
            val_error=self.val_error,
            learning_rate=learning_rate,
            max_epochs=epochs,
            patience=patience,
            phase=name,
            progress=self.progress,
        )
        self.record_phase(name, result.history, result.losses)
        return result.params

    def record_phase(self, name: str, history: list[float], step_losses: list[float]) -> None:
        """Append one phase: ``history`` has one entry more than ``step_losses`` (its starting point),
        which is dropped unless this is the first phase."""
        if not self.history:
            self.history.append(history[0])
        start = len(self.losses)
        self.history.extend(history[1:])
        self.losses.extend(step_losses)
        self.phases.append((name, start, len(self.losses)))
