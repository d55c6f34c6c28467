"""The learned-IK core (plugins/solvers/pdmission_solvers/learned): FK in torch, data, network, estimators."""

import io
import math

import numpy as np
import pytest
import torch
from pdmission_solvers.learned import (
    BPRegressor,
    LearnedIKEstimator,
    Network,
    PSOBPRegressor,
    STPSOBPRegressor,
    TorchArm,
    make_dataset,
    resolve_device,
)
from pdmission_solvers.learned.repulsion import beta, repulsion
from pdmission_solvers.learned.swarm import Swarm, SwarmSettings
from pdmission_solvers.learned.velocity import LSTMVelocityModel

from pdmission.model.arm import latin_hypercube, paper_arm

ARM = paper_arm()
DATA = make_dataset(ARM, pool=600, draw=200, seed=3)

TINY = {
    BPRegressor: dict(max_epochs=60, patience=20, finetune_epochs=15, starts=2),
    PSOBPRegressor: dict(n_particles=8, n_iterations=12, finetune_epochs=15, patience=10, starts=2),
    STPSOBPRegressor: dict(
        n_particles=8, n_iterations=16, finetune_epochs=10, patience=10, k_neighbours=3, starts=2,
        lstm_hidden=8, lstm_window=3, lstm_epochs=15, lstm_warmup=5, lstm_retrain=6, lstm_memory=8,
    ),
}
ESTIMATORS = list(TINY)


def tiny(cls, random_state=0, **extra):
    return cls(cls.Settings(**{**TINY[cls], **extra}), random_state=random_state)


@pytest.fixture(scope="module")
def fitted():
    return {cls: tiny(cls).fit_dataset(DATA, ARM) for cls in ESTIMATORS}


# -- forward kinematics in torch ------------------------------------------------------------------------


@pytest.mark.parametrize("dtype, atol", [(torch.float32, 1e-3), (torch.float64, 1e-9)])
def test_torch_fk_matches_numpy_fk(dtype, atol):
    q = latin_hypercube(ARM, 500, np.random.default_rng(0)).reshape(5, 100, 6)
    out = TorchArm(ARM, dtype=dtype).fk(torch.as_tensor(q, dtype=dtype))
    assert out.shape == (5, 100, 3) and out.dtype == dtype
    np.testing.assert_allclose(out.numpy(), ARM.fk(q), rtol=0, atol=atol)
    single = TorchArm(ARM, dtype=dtype).fk(torch.as_tensor(ARM.home_rad, dtype=dtype))
    np.testing.assert_allclose(single.numpy(), [477, 0, 1520], atol=atol)


def test_torch_fk_gradient_is_the_position_jacobian():
    q = torch.as_tensor(latin_hypercube(ARM, 4, np.random.default_rng(1)), dtype=torch.float64)
    jac = torch.autograd.functional.jacobian(lambda v: TorchArm(ARM, dtype=torch.float64).fk(v), q[0])
    np.testing.assert_allclose(jac.numpy(), ARM.jacobian(q[0].numpy())[:3], atol=1e-9)


def test_torch_fk_rejects_wrong_joint_count():
    with pytest.raises(ValueError, match="6"):
        TorchArm(ARM).fk(torch.zeros(2, 5))


# -- data -----------------------------------------------------------------------------------------------


def test_dataset_sizes_and_contents():
    data = make_dataset(ARM)  # the paper's 10,000 / 3,000 / 70-15-15
    assert [len(getattr(data, f"x_{p}")) for p in ("train", "val", "test")] == [2100, 450, 450]
    for part in ("train", "val", "test"):
        x, q = getattr(data, f"x_{part}"), getattr(data, f"q_{part}")
        assert q.shape == (len(x), 6) and ARM.within_limits(q, atol=0).all()
        np.testing.assert_allclose(x, ARM.fk(q))
    everything = np.concatenate([data.q_train, data.q_val, data.q_test])
    assert len(np.unique(everything, axis=0)) == 3000
    with pytest.raises(AttributeError):
        data.x_train = data.x_val  # frozen


def test_dataset_is_reproducible_from_its_seed():
    a, b, c = (make_dataset(ARM, pool=500, draw=100, seed=s) for s in (5, 5, 6))
    assert np.array_equal(a.q_train, b.q_train) and np.array_equal(a.x_test, b.x_test)
    assert not np.array_equal(a.q_train, c.q_train)


@pytest.mark.parametrize(
    "split, message",
    [((0.7, 0.2, 0.2), "sum to 1"), ((0.7, 0.3), "three"), ((1.2, -0.1, -0.1), "positive"),
     ((0.5, 0.5, 0.0), "positive"), (("a", 0.5, 0.5), "three fractions"), ((0.7, 0.15, math.nan), "positive")],
)
def test_bad_split_is_a_clear_value_error(split, message):
    with pytest.raises(ValueError, match=message):
        make_dataset(ARM, pool=100, draw=50, split=split)


def test_bad_sizes_are_value_errors():
    with pytest.raises(ValueError, match="draw"):
        make_dataset(ARM, pool=100, draw=200)
    with pytest.raises(ValueError, match="empty"):
        make_dataset(ARM, pool=100, draw=3, split=(0.98, 0.01, 0.01))


# -- the network ----------------------------------------------------------------------------------------


def test_network_shapes_layout_and_limits():
    net = Network.for_data(ARM, DATA.x_train)
    assert net.n_params == 3 * 7 + 7 + 7 * 6 + 6 == 76
    assert Network.for_data(ARM, DATA.x_train, hidden=4).n_params == 3 * 4 + 4 + 4 * 6 + 6
    params = net.init(5, torch.Generator().manual_seed(0), dtype=torch.float64) * 3
    x = torch.tensor(DATA.x_train, dtype=torch.float64)
    q = net.forward(params, x)
    assert q.shape == (5, len(x), 6)
    assert ARM.within_limits(q.numpy().reshape(-1, 6), atol=1e-12).all()
    # The documented layout, written out by hand for particle 2 at every point.
    p = params[2].numpy()
    w1, b1, w2, b2 = p[:21].reshape(7, 3), p[21:28], p[28:70].reshape(6, 7), p[70:]
    xn = 2 * (DATA.x_train - np.array(net.x_low)) / (np.array(net.x_high) - np.array(net.x_low)) - 1
    hidden = 1 / (1 + np.exp(-(xn @ w1.T + b1)))
    mid, half = (ARM.upper + ARM.lower) / 2, (ARM.upper - ARM.lower) / 2
    np.testing.assert_allclose(q[2].numpy(), mid + half * np.tanh(hidden @ w2.T + b2), atol=1e-12)


def test_network_batched_equals_one_at_a_time():
    net = Network.for_data(ARM, DATA.x_train)
    params = net.init(6, torch.Generator().manual_seed(1))
    x = torch.tensor(DATA.x_val[:10], dtype=torch.float32)
    batched = net.forward(params, x)
    for i in range(6):
        for n in range(10):
            torch.testing.assert_close(batched[i, n], net.forward(params[i : i + 1], x[n : n + 1])[0, 0])


def test_network_init_is_deterministic():
    net = Network.for_data(ARM, DATA.x_train)
    a, b = (net.init(3, torch.Generator().manual_seed(9)) for _ in range(2))
    assert torch.equal(a, b) and not torch.equal(a, net.init(3, torch.Generator().manual_seed(10)))
    with pytest.raises(ValueError, match="76"):
        net.forward(torch.zeros(2, 75), torch.zeros(3, 3))


# -- the estimators: conventions ------------------------------------------------------------------------


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_fit_returns_self_and_learned_state_ends_in_underscore(cls):
    settings = dict(TINY[cls], random_state=4)
    model = cls(**settings)
    assert model.get_params() == {**cls().get_params(), **settings}
    assert model.settings == cls.Settings(**TINY[cls])  # keywords and a settings model build the same
    before = set(vars(model))
    assert model.fit_dataset(DATA, ARM) is model
    learned = set(vars(model)) - before
    assert learned and all(name.endswith("_") and not name.startswith("_") for name in learned), learned
    assert set(vars(model)) - learned == before
    assert model.get_params() == {**cls().get_params(), **settings}  # settings unchanged
    for name in ("params_", "history_", "loss_curve_", "phases_", "n_iter_", "fit_time_", "val_error_"):
        assert hasattr(model, name)
    assert model.params_.shape == (76,)
    assert len(model.history_) == model.n_iter_ + 1 == len(model.loss_curve_) + 1
    assert [p[0] for p in model.phases_] == list(cls.phases)
    assert model.phases_[-1][2] == model.n_iter_


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_predictions_are_inside_the_limits(cls, fitted):
    model = fitted[cls]
    far = np.array([[5000.0, -5000.0, 9000.0], [0.0, 0.0, 0.0]])
    for x in (DATA.x_test, far):
        q = model.predict(x)
        assert q.shape == (len(x), 6) and q.dtype == np.float64
        assert ARM.within_limits(q, atol=0).all()
    assert model.predict(DATA.x_test[0]).shape == (1, 6)
    np.testing.assert_allclose(
        model.positioning_error(DATA.x_test), np.linalg.norm(ARM.fk(model.predict(DATA.x_test)) - DATA.x_test, axis=1)
    )


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_same_seed_same_params_other_seed_other_params(cls, fitted):
    again = tiny(cls).fit_dataset(DATA, ARM)
    assert torch.equal(again.params_, fitted[cls].params_)
    assert np.array_equal(again.history_, fitted[cls].history_)
    other = tiny(cls, random_state=1).fit_dataset(DATA, ARM)
    assert not torch.equal(other.params_, fitted[cls].params_)


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_state_round_trip_gives_identical_predictions(cls, fitted):
    model = fitted[cls]
    buffer = io.BytesIO()
    torch.save(model.state_dict(), buffer)
    buffer.seek(0)
    state = torch.load(buffer, weights_only=True)
    for loader in (cls, LearnedIKEstimator):
        back = loader.from_state(state)
        assert type(back) is cls and back.get_params() == model.get_params()
        assert np.array_equal(back.predict(DATA.x_test), model.predict(DATA.x_test))
        assert np.array_equal(back.history_, model.history_) and back.phases_ == model.phases_
    other = next(c for c in ESTIMATORS if c is not cls)
    with pytest.raises(ValueError, match=cls.__name__):
        other.from_state(state)
    with pytest.raises(ValueError):
        cls.from_state({"format": "something else"})
    with pytest.raises(ValueError, match="incomplete"):
        cls.from_state({k: v for k, v in state.items() if k != "params"})


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_progress_reports_every_step(cls):
    calls = []
    model = tiny(cls).fit_dataset(DATA, ARM, progress=lambda *a: calls.append(a))
    assert [c[0] for c in calls if c[1] == 0] == list(cls.phases)
    assert len(calls) == model.n_iter_ + len(cls.phases)
    for phase, step, total, error in calls:
        assert 0 <= step <= total and math.isfinite(error) and error > 0


def test_unfitted_model_and_bad_inputs():
    with pytest.raises(RuntimeError, match="not fitted"):
        BPRegressor().predict(DATA.x_test)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        tiny(BPRegressor).fit(DATA.x_train[:, :2], DATA.q_train, DATA.x_val, DATA.q_val, ARM)
    with pytest.raises(ValueError, match="q_train"):
        tiny(BPRegressor).fit(DATA.x_train, DATA.q_train[:-1], DATA.x_val, DATA.q_val, ARM)


@pytest.mark.parametrize(
    "cls, settings, name",
    [(PSOBPRegressor, {"n_particles": 0}, "n_particles"), (BPRegressor, {"learning_rate": -0.01}, "learning_rate"),
     (BPRegressor, {"max_epochs": 0}, "max_epochs"), (PSOBPRegressor, {"w_min": 1.0, "w_max": 0.5}, "w_min"),
     (STPSOBPRegressor, {"n_particles": 5, "k_neighbours": 5}, "k_neighbours"),
     (STPSOBPRegressor, {"gamma": 1.5}, "gamma"), (BPRegressor, {"hidden": 2.5}, "hidden"),
     (PSOBPRegressor, {"n_particles": 3, "starts": 4}, "starts"), (BPRegressor, {"epochs": 3}, "epochs"),
     (BPRegressor, {"device": "tpu"}, "device"), (BPRegressor, {"random_state": 1.5}, "random_state")],
)
def test_impossible_settings_are_value_errors_at_construction(cls, settings, name):
    with pytest.raises(ValueError, match=name):
        cls(**settings)


@pytest.mark.skipif(torch.cuda.is_available(), reason="a GPU is present")
@pytest.mark.parametrize("cls", ESTIMATORS)
def test_cuda_without_a_gpu_is_a_value_error(cls):
    with pytest.raises(ValueError, match="CUDA was asked for but is not available"):
        cls(device="cuda").fit_dataset(DATA, ARM)
    with pytest.raises(ValueError, match="CUDA was asked for but is not available"):
        resolve_device("cuda:0")


def test_fit_leaves_torch_global_random_state_alone():
    before = torch.random.get_rng_state()
    tiny(STPSOBPRegressor).fit_dataset(DATA, ARM)
    assert torch.equal(torch.random.get_rng_state(), before)


def test_fit_restores_the_torch_thread_count():
    before = torch.get_num_threads()
    tiny(BPRegressor, n_threads=1).fit_dataset(DATA, ARM)
    assert torch.get_num_threads() == before


# -- the estimators: what they learn --------------------------------------------------------------------


def test_bp_improves_on_its_initial_error(fitted):
    model = fitted[BPRegressor]
    assert model.val_error_ < model.history_[0]
    assert model.val_error_ == pytest.approx(model.history_.min(), rel=1e-5)
    assert np.all(np.diff(model.loss_curve_[:20]) < 0)  # the joint MSE falls steadily at first


@pytest.mark.parametrize("cls", [PSOBPRegressor, STPSOBPRegressor])
def test_swarm_best_fitness_never_rises_and_finetuning_never_hurts(cls, fitted):
    model = fitted[cls]
    name, start, stop = model.phases_[0]
    fitness = model.loss_curve_[start:stop]
    assert len(fitness) == model.settings.n_iterations
    assert np.all(np.diff(fitness) <= 0) and fitness[-1] < fitness[0]
    assert model.gbest_fitness_ == fitness[-1]
    swarm_end = model.history_[stop]  # validation error of the swarm's final gbest
    assert model.val_error_ <= swarm_end * (1 + 1e-5)


def test_finetune_off_returns_gbest():
    model = tiny(PSOBPRegressor, finetune_epochs=0).fit_dataset(DATA, ARM)
    assert model.phases_ == [("pso", 0, model.settings.n_iterations)]
    assert model.val_error_ == pytest.approx(model.history_[-1], rel=1e-5)  # gbest is the best personal best


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_phase_contributions_follow_the_history(cls, fitted):
    model = fitted[cls]
    contributions = model.phase_contributions()
    assert [c[0] for c in contributions] == list(cls.phases)
    assert contributions[0][1] == model.history_[0]
    assert all(after <= before for _, before, after in contributions)
    assert contributions[-1][2] == pytest.approx(model.val_error_, rel=1e-5)


@pytest.mark.parametrize("finetune", [0, 15])
def test_several_starts_keep_the_best_on_validation(finetune):
    model = tiny(BPRegressor, starts=3, finetune_epochs=finetune).fit_dataset(DATA, ARM)
    # history_ is the best of the starts at every step, so the kept start is the lowest any start reached
    assert model.val_error_ == pytest.approx(model.history_.min(), rel=1e-5)


def test_a_region_keeps_every_sample_inside_its_box():
    low, high = np.array([380.0, -400.0, 500.0]), np.array([680.0, 400.0, 1500.0])
    data = make_dataset(ARM, pool=2000, draw=150, seed=2, box=(low, high))
    for part in ("train", "val", "test"):
        x = getattr(data, f"x_{part}")
        assert ((x >= low) & (x <= high)).all()
        np.testing.assert_allclose(x, ARM.fk(getattr(data, f"q_{part}")))
    again = make_dataset(ARM, pool=2000, draw=150, seed=2, box=(low, high))
    assert np.array_equal(again.q_train, data.q_train)
    with pytest.raises(ValueError, match="too few reachable points"):
        make_dataset(ARM, pool=50, draw=10, seed=2, box=(np.full(3, 5000.0), np.full(3, 5001.0)))


# -- STPSO's pieces -------------------------------------------------------------------------------------


def synthetic_trajectories(particles=12, steps=30, dim=20, seed=0, basis_seed=0):
    """Personal bests whose velocities turn steadily (0.3 rad a step) inside one 3-dimensional subspace."""
    basis = torch.linalg.qr(torch.randn(dim, 3, generator=torch.Generator().manual_seed(basis_seed),
                                        dtype=torch.float64))[0]
    coef = torch.randn(particles, 3, generator=torch.Generator().manual_seed(100 + seed), dtype=torch.float64)
    c, s = math.cos(0.3), math.sin(0.3)
    turn = torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    steps_ = [coef]
    for _ in range(steps - 1):
        steps_.append(steps_[-1] @ turn.T)
    v = torch.stack(steps_) @ basis.T
    return torch.cat([torch.zeros(1, particles, dim, dtype=torch.float64), v.cumsum(0)])


@pytest.mark.slow
def test_lstm_learns_personal_best_velocities_better_than_zero():
    pbest = synthetic_trajectories()
    model = LSTMVelocityModel(n_features=5, hidden=16, window=4, generator=torch.Generator().manual_seed(0),
                              dtype=torch.float64)
    assert not model.fitted and torch.equal(model.predict(pbest), torch.zeros_like(pbest[-1]))
    model.fit(pbest[:20], epochs=200, learning_rate=0.01)
    assert model.basis.shape == (20, 5) and model.loss < 0.1 * model.baseline
    learned, zero = model.mse(pbest[:20])
    assert learned < 0.1 * zero
    later, zero_later = model.mse(pbest[15:])  # mostly steps it was not trained on
    assert later < 0.2 * zero_later
    others, zero_others = model.mse(synthetic_trajectories(seed=1))  # particles it has never seen
    assert others < 0.2 * zero_others
    assert model.predict(pbest[:20]).shape == (12, 20)


def test_lstm_forward_is_the_textbook_cell():
    """The meta-device nn.LSTM run through functional_call computes the standard LSTM on our weights."""
    model = LSTMVelocityModel(n_features=3, hidden=4, window=3, generator=torch.Generator().manual_seed(2),
                              dtype=torch.float64)
    model._init_weights(3)
    w = {k: v.detach() for k, v in model.weights.items()}
    seq = torch.randn(5, 3, 3, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    h = c = torch.zeros(5, 4, dtype=torch.float64)
    for t in range(3):
        gates = seq[:, t] @ w["weight_ih_l0"].T + w["bias_ih_l0"] + h @ w["weight_hh_l0"].T + w["bias_hh_l0"]
        i, f, g, o = gates.chunk(4, dim=1)
        c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        h = torch.sigmoid(o) * torch.tanh(c)
    torch.testing.assert_close(model._forward(seq), h @ w["out.weight"].T + w["out.bias"])


def test_lstm_needs_enough_history_and_is_deterministic():
    pbest = synthetic_trajectories()
    model = LSTMVelocityModel(window=4, hidden=8, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    with pytest.raises(ValueError, match="at least 6"):
        model.fit(pbest[:5], epochs=1)
    runs = [
        LSTMVelocityModel(window=4, hidden=8, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
        .fit(pbest[:15], epochs=5).predict(pbest[:15])
        for _ in range(2)
    ]
    assert torch.equal(*runs)


def test_repulsion_pushes_near_identical_particles_apart():
    x = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 1.01], [1.0, 1.02, 1.0]], dtype=torch.float64)
    push = repulsion(x, k=2, gamma=0.9, coefficient=0.5)
    assert push.abs().sum() > 0
    moved = x + push
    for i in range(3):
        for j in range(i + 1, 3):
            assert (moved[i] - moved[j]).norm() > (x[i] - x[j]).norm()
    # Eq. 12 by hand for particle 0.
    cos = lambda a, b: float(a @ b / (a.norm() * b.norm()))  # noqa: E731
    expected = 0.5 * sum((cos(x[0], x[j]) - 0.9) * (x[0] - x[j]) for j in (1, 2))
    torch.testing.assert_close(push[0], expected)


def test_repulsion_ignores_dissimilar_and_far_particles():
    orthogonal = torch.eye(4, dtype=torch.float64)
    assert torch.equal(repulsion(orthogonal, k=3, gamma=0.9, coefficient=0.5), torch.zeros_like(orthogonal))
    # Particle 0's single nearest neighbour is 1 (similar); 2 is similar too but farther: only 1 pushes.
    x = torch.tensor([[1.0, 0.0], [1.0, 0.01], [10.0, 0.5]], dtype=torch.float64)
    push = repulsion(x, k=1, gamma=0.9, coefficient=1.0)
    sim01 = float(x[0] @ x[1] / (x[0].norm() * x[1].norm()))
    torch.testing.assert_close(push[0], (sim01 - 0.9) * (x[0] - x[1]))


def test_beta_schedule_is_eq_13():
    assert [beta(t, 100) for t in (0, 29)] == [0.5, 0.5]
    assert beta(30, 100) == pytest.approx(0.5) and beta(50, 100) == pytest.approx(0.3)
    assert beta(69, 100) == pytest.approx(0.5 - 0.4 * 39 / 40)
    assert [beta(t, 100) for t in (70, 99, 100)] == [0.1, 0.1, 0.1]


def test_velocity_clipping_bounds_every_step():
    settings = SwarmSettings(n_particles=10, n_iterations=30, c1=8.0, c2=8.0, w_max=1.5, w_min=1.5, bound=5.0,
                             velocity_clip=0.2)
    g = torch.Generator().manual_seed(0)
    x0 = (torch.rand(10, 7, generator=g, dtype=torch.float64) * 2 - 1) * 5
    swarm = Swarm(lambda x: (x - 3).pow(2).sum(1), x0, settings, g)
    for _ in range(30):
        before = swarm.x.clone()
        swarm.step(extra=torch.full_like(before, 100.0))
        assert (swarm.x - before).abs().max() <= 0.2 * 10 + 1e-12
        assert swarm.x.abs().max() <= 5.0
    unclipped = Swarm(lambda x: x.pow(2).sum(1), x0, SwarmSettings(**{**vars(settings), "velocity_clip": None}), g)
    unclipped.step(extra=torch.full_like(x0, 100.0))
    assert (unclipped.x == 5.0).any()  # without Eq. 14 the push reaches the wall in one step


def test_swarm_inertia_decays_linearly_and_finds_a_simple_minimum():
    settings = SwarmSettings(n_particles=20, n_iterations=100, c1=2.0, c2=2.0, w_max=0.9, w_min=0.4, bound=5.0)
    g = torch.Generator().manual_seed(0)
    swarm = Swarm(lambda x: (x - 1).pow(2).sum(1), torch.rand(20, 3, generator=g) * 10 - 5, settings, g)
    assert swarm.inertia(0) == 0.9 and swarm.inertia(50) == pytest.approx(0.65) and swarm.inertia(100) == 0.4
    for _ in range(100):
        swarm.step()
    assert swarm.gbest_f < 1e-3


def test_stpso_trains_and_uses_its_lstm(fitted):
    model = fitted[STPSOBPRegressor]
    # warm-up 5, retrain every 6, 16 iterations: trained after iterations 5 and 11
    assert [t for t, _, _ in model.lstm_fits_] == [5, 11]
    assert all(math.isfinite(loss) and math.isfinite(zero) for _, loss, zero in model.lstm_fits_)
    without = tiny(STPSOBPRegressor, lstm_epochs=0).fit_dataset(DATA, ARM)
    assert without.lstm_fits_ == []
    assert not torch.equal(without.params_, model.params_)
    assert model.alpha(0) == 0.5 and model.alpha(model.settings.n_iterations) == pytest.approx(0.1)


def _kernel_points(net, x):
    from pdmission_solvers.learned.levenberg import TrainingPoints

    return TrainingPoints(net, ARM, torch.as_tensor(x, dtype=torch.float64))


def _random_weights(net, count, seed):
    params = net.init(count, torch.Generator().manual_seed(seed), dtype=torch.float64)
    noise = torch.randn(params.shape, generator=torch.Generator().manual_seed(seed + 1), dtype=torch.float64)
    return params + 0.1 * noise


def test_the_compiled_normal_equations_are_those_of_autograds_jacobian():
    net = Network.for_data(ARM, DATA.x_train)
    params = _random_weights(net, 3, 5)
    x = torch.tensor(DATA.x_train[:40], dtype=torch.float64)
    arm = TorchArm(ARM, dtype=torch.float64)
    cost, normal, gradient = _kernel_points(net, x).normal_equations(params.numpy())
    assert normal.shape == (3, 76, 76) and gradient.shape == (3, 76)
    for k in range(3):  # autograd's Jacobian of the residuals by the 76 weights and biases, one start at a time
        residuals = lambda v: (arm.fk(net.forward(v.unsqueeze(0), x)) - x).reshape(-1)  # noqa: E731
        jac = torch.autograd.functional.jacobian(residuals, params[k]).numpy()
        r = residuals(params[k]).numpy()
        scale = np.abs(jac.T @ jac).max()
        assert cost[k] == pytest.approx(float(r @ r), rel=1e-12)
        np.testing.assert_allclose(normal[k], jac.T @ jac, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(gradient[k], jac.T @ r, rtol=0, atol=1e-9 * np.abs(jac.T @ r).max())


def test_the_compiled_gradient_is_the_finite_difference_of_the_sum_of_squares():
    net = Network.for_data(ARM, DATA.x_train)
    params = _random_weights(net, 1, 8).numpy()
    points = _kernel_points(net, DATA.x_train[:40])
    _, _, gradient = points.normal_equations(params)
    step = 1e-6
    for i in range(params.shape[1]):  # ∂(½ Σ r²)/∂w_i = (Jᵀr)_i, by central differences
        up, down = params.copy(), params.copy()
        up[0, i] += step
        down[0, i] -= step
        difference = (points.squared_errors(up).sum() - points.squared_errors(down).sum()) / (4 * step)
        assert difference == pytest.approx(gradient[0, i], rel=1e-5, abs=1e-6 * np.abs(gradient).max())


def test_the_compiled_tool_points_are_the_networks_through_torchs_fk():
    net = Network.for_data(ARM, DATA.x_train)
    params = _random_weights(net, 2, 11)
    x = torch.tensor(DATA.x_val, dtype=torch.float64)
    expected = (TorchArm(ARM, dtype=torch.float64).fk(net.forward(params, x)) - x).pow(2).sum(dim=-1)
    np.testing.assert_allclose(_kernel_points(net, x).squared_errors(params.numpy()), expected.numpy(), rtol=1e-9)


def _finetune(starts, net, **settings):
    from pdmission_solvers.learned import levenberg

    x, x_val = (torch.tensor(a, dtype=torch.float32) for a in (DATA.x_train, DATA.x_val))
    return levenberg.train(starts, net, ARM, x, x_val, phase="finetune", **settings)


def test_racing_starts_keeps_the_best_start_and_runs_fewer_of_them():
    net = Network.for_data(ARM, DATA.x_train)
    starts = net.init(4, torch.Generator().manual_seed(1))
    run = dict(max_iterations=12, patience=50)
    alone = _finetune(starts, net, halving=0, **run)
    raced = _finetune(starts, net, halving=3, **run)
    # after 3 iterations the two starts that were behind stop, after 6 one more: the last runs on alone
    assert raced.history[:4] == alone.history[:4]
    leader = int(torch.argmin(raced.errors))
    torch.testing.assert_close(raced.params[leader], alone.params[leader])
    assert float(raced.errors.min()) == pytest.approx(float(alone.errors[leader]))
    assert raced.history[0] > float(raced.errors.min())


def test_a_margin_stops_the_starts_far_behind_and_keeps_the_answer():
    from pdmission_solvers.learned.levenberg import MARGIN_FROM

    net = Network.for_data(ARM, DATA.x_train)
    starts = net.init(4, torch.Generator().manual_seed(2))
    run = dict(max_iterations=MARGIN_FROM + 10, patience=500)
    alone = _finetune(starts, net, **run)
    raced = _finetune(starts, net, margin=0.0, **run)  # at the first check every start but the leader stops
    leader = int(torch.argmin(alone.errors))
    assert int(torch.argmin(raced.errors)) == leader
    assert torch.equal(raced.params[leader], alone.params[leader]) and raced.history == alone.history
    assert all(float(raced.errors[k]) >= float(alone.errors[k]) for k in range(4))
    # the training loss is the mean over the starts still running: the same until the check, the leader's after it
    assert raced.losses[:MARGIN_FROM] == alone.losses[:MARGIN_FROM]
    assert all(a != b for a, b in zip(raced.losses[MARGIN_FROM:], alone.losses[MARGIN_FROM:]))
    again = _finetune(starts, net, margin=0.0, **run)  # the same starts, the same weights
    assert torch.equal(again.params, raced.params)


@pytest.mark.parametrize("finetune", ["lm", "adam"])
def test_finetuning_fits_the_positioning_error_by_either_method(finetune):
    model = tiny(BPRegressor, finetune=finetune, finetune_epochs=20).fit_dataset(DATA, ARM)
    (_, bp_before, bp_after), (_, before, after) = model.phase_contributions()
    assert after < before and model.val_error_ == pytest.approx(after, rel=1e-5)
