"""The Gymnasium environments: the checker, determinism, the vector environment against single
ones, termination, and a learner that improves the return."""

import re
import subprocess
import sys
import textwrap

import gymnasium as gym  # a test dependency: a missing install fails here, it is not skipped
import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane.envs import (
    ENV_ID,
    ActionSettings,
    EpisodeRanges,
    ObservationSettings,
    RewardWeights,
    ShipCraneEnv,
    ShipCraneVectorEnv,
    default_scenario,
)


def short_base(duration=3.0, **changes):
    """The default episode, short (a 2 s move) and controlled every 1 ms step unless asked
    otherwise (so that a step is one RK4 step), so that tests run in milliseconds."""
    s = default_scenario()
    return s.replace(duration=duration, move=oc.Move(duration=2.0), **{"control_period": None, **changes})


def rollout(env, actions, seed):
    """Observations and rewards of one episode under a fixed action sequence."""
    obs, _ = env.reset(seed=seed)
    observations, rewards = [obs], []
    for a in actions:
        obs, r, terminated, truncated, _ = env.step(a)
        observations.append(obs)
        rewards.append(r)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards)


REGISTRATION_ORDERS = {
    # import offshore_crane does not import Gymnasium, and registers when Gymnasium is imported.
    "package first": "import sys, offshore_crane\nassert 'gymnasium' not in sys.modules\nimport gymnasium.spaces, gymnasium",
    "gymnasium first": "import gymnasium, offshore_crane",
    "module:id form": "import gymnasium\nenv_id = 'offshore_crane:' + env_id",
    # The usual probe for an optional dependency looks for Gymnasium without importing it.
    "probed first": "import importlib.util, offshore_crane\nassert importlib.util.find_spec('gymnasium')\nimport gymnasium",
}


@pytest.mark.parametrize("order", sorted(REGISTRATION_ORDERS))
def test_registered_whatever_the_import_order(order):
    code = (
        f"env_id = {ENV_ID!r}\n"
        + REGISTRATION_ORDERS[order]
        + (
            "\nenv = gymnasium.make(env_id)\nprint(type(env.unwrapped).__name__)"
            "\nprint(type(gymnasium.make_vec(env_id, num_envs=2, vectorization_mode='vector_entry_point')).__name__)"
        )
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["ShipCraneEnv", "ShipCraneVectorEnv"], p.stdout


def test_registered_and_passes_the_checker():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, base=short_base(), render_mode="rgb_array")
    assert env.spec.id == ENV_ID
    check_env(env.unwrapped, skip_render_check=False)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    # The drawing is not blank: the crane, rope and container are on it.
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10


def test_zero_residual_is_the_simulators_tp_smc_run_bit_for_bit():
    env = ShipCraneEnv(base=short_base())
    observations, _ = rollout(env, [np.zeros(3)] * 5000, seed=7)
    result = oc.simulate(env.scenario.replace(record_every=1))
    n = len(observations)
    assert n == len(result.t)  # ran to the time limit
    assert np.array_equal(observations[:, :5], result.q)
    assert np.array_equal(observations[:, 5:10], result.qd)
    # The ship in the observation is the scenario's sea at the sample times.
    ship = env.scenario.ship.sample(result.t)
    np.testing.assert_allclose(observations[:, 19:], ship, rtol=0, atol=1e-9)


def test_the_default_control_period_and_the_observation_options(tmp_path):
    # The default episode steps 50 ms (50 RK4 steps of 1 ms): 600 steps in 30 s. Its states are
    # the simulator's every 50th, bit for bit; float32 and relative observations are the same
    # numbers converted, within finite bounds.
    env = ShipCraneEnv()
    assert env.base.control_every == 50
    observations, _ = rollout(env, [np.zeros(3)] * 1000, seed=3)
    assert len(observations) <= 601
    result = oc.simulate(env.scenario.replace(record_every=50))
    assert np.array_equal(observations[:, :5], result.q[: len(observations)])
    assert env.observation_space.contains(observations[-1])
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))
    relative = ShipCraneEnv(observation=ObservationSettings(dtype="float32", relative=True))
    rel, _ = rollout(relative, [np.zeros(3)] * 20, seed=3)
    assert rel.dtype == np.float32 and relative.observation_space.dtype == np.float32
    expected = observations[:21].copy()
    expected[:, 0:3] -= expected[:, 10:13]
    expected[:, 5:8] -= expected[:, 13:16]
    np.testing.assert_array_equal(rel, expected.astype(np.float32))
    slow = ShipCraneEnv(control_period=0.1)
    assert slow.base.control_every == 100
    with pytest.raises(oc.InvalidInputError, match="control_period = -1"):
        ShipCraneEnv(control_period=-1)
    with pytest.raises(oc.InvalidInputError, match=r"observation\.dtype = 'float16'"):
        ObservationSettings(dtype="float16")
    vector = ShipCraneVectorEnv(2, observation=ObservationSettings(dtype="float32"), control_period=0.1)
    obs, _ = vector.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (2, 28)
    obs, *_ = vector.step(np.zeros((2, 3)))
    assert obs.dtype == np.float32 and vector.single_observation_space.contains(obs[0])


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    env = ShipCraneEnv(base=short_base())
    actions = np.random.default_rng(0).uniform(-1, 1, size=(400, 3))
    a1, r1 = rollout(env, actions, seed=11)
    name = env.scenario.name
    a2, r2 = rollout(env, actions, seed=11)
    assert env.scenario.name == name
    assert np.array_equal(a1, a2) and np.array_equal(r1, r2)
    b, _ = rollout(env, actions, seed=12)
    assert env.scenario.name != name
    assert not np.array_equal(a1[1:], b[1:])


def test_reset_draws_within_the_ranges():
    ranges = EpisodeRanges(
        hs=(1.0, 1.0), tp=(7.0, 8.0), payload_mass=(18000.0, 19000.0), start_rope=(9.5, 9.5)
    )
    env = ShipCraneEnv(base=short_base(), ranges=ranges)
    for seed in range(5):
        env.reset(seed=seed)
        s = env.scenario
        assert 18000.0 <= s.plant.payload_mass <= 19000.0
        assert s.move.start[2] == 9.5
        assert 7.0 <= float(s.name.split("Tp=")[1].split()[0]) <= 8.0
        assert abs(s.ship.waves.significant_height - 1.0) < 0.15  # 200 components of a 1 m sea


@pytest.mark.parametrize(
    ("n", "control_period", "steps"),
    [
        # 0.3 s episodes of 1 ms periods, stepped 700 times: every environment resets twice. A
        # call of 4 integrator steps runs on the calling thread.
        (4, None, 700),
        # 10 ms periods: a call of 50 integrator steps is split, 3 episodes on the calling
        # thread and 2 on the pool's.
        (5, 0.01, 70),
    ],
)
def test_vector_env_equals_single_envs_with_autoreset(n, control_period, steps):
    base = short_base(duration=0.3, control_period=control_period)
    seed = 40
    actions = np.random.default_rng(1).uniform(-1, 1, size=(steps, n, 3))
    venv = ShipCraneVectorEnv(n, base=base, threads=2)
    obs, _ = venv.reset(seed=seed)
    vector = [obs]
    vector_rewards, vector_done = [], []
    for k in range(steps):
        obs, r, term, trunc, _ = venv.step(actions[k])
        vector.append(obs)
        vector_rewards.append(r)
        vector_done.append(term | trunc)
    vector = np.array(vector)
    for i in range(n):
        env = ShipCraneEnv(base=base)
        obs, _ = env.reset(seed=seed + i)
        single, rewards, done = [obs], [], False
        for k in range(steps):
            if done:  # NEXT_STEP autoreset: the action is ignored, the reset observation returned
                obs, _ = env.reset()
                r, done = 0.0, False
            else:
                obs, r, term, trunc, _ = env.step(actions[k, i])
                done = term or trunc
            single.append(obs)
            rewards.append(r)
        assert np.array_equal(np.array(single), vector[:, i]), f"environment {i}"
        assert np.array_equal(np.array(rewards), np.array(vector_rewards)[:, i])
    assert np.array(vector_done).sum() >= 2 * n


def test_a_diverged_plant_terminates_the_episode_without_raising():
    # Whole forces of 1e200 N on the trolley: its speed overflows within a few steps (the model
    # itself has no singularity a bounded force reaches quickly: the sway only tends to pi/2).
    env = ShipCraneEnv(base=short_base(), action=ActionSettings(mode="force", scale=(1e3, 1e200, 4e5)))
    env.reset(seed=0)
    for _ in range(100):
        obs, r, terminated, truncated, info = env.step(np.array([0.0, 1.0, -0.5]))
        if terminated or truncated:
            break
    assert terminated and not truncated  # within the 100 steps
    assert info["status"] == "diverged"
    assert "diverged" in info["message"]
    assert r == -RewardWeights().divergence
    assert np.all(np.isfinite(obs))  # the last good state
    assert env.episode.status == "diverged"
    with pytest.raises(oc.InvalidInputError, match="has ended"):
        env.step(np.zeros(3))


def test_a_plant_diverged_part_way_through_a_period_stays_at_the_periods_start():
    # Whole forces of 1e10 N on the trolley: stepped 1 ms at a time the plant diverges after
    # step 51 (measured); in 10 ms periods that is part-way through the period from step 50,
    # and the episode shows the state it last returned, at step 50.
    def diverge(control_period):
        base = short_base(control_period=control_period)
        env = ShipCraneEnv(base=base, action=ActionSettings(mode="force", scale=(1e3, 1e10, 4e5)))
        obs, _ = env.reset(seed=0)
        terminated = False
        while not terminated:
            last, time, ship = obs, env.episode.time, env.episode.ship
            obs, _, terminated, truncated, info = env.step(np.array([0.0, 1.0, -0.5]))
            assert not truncated
        assert info["status"] == "diverged"
        assert np.array_equal(obs, last)
        assert np.array_equal(env.episode.q, last[:5]) and np.array_equal(env.episode.qd, last[5:10])
        assert env.episode.time == time and np.array_equal(env.episode.ship, ship)
        return info["message"], time

    message, _ = diverge(None)
    assert "(step 51)" in message, message
    message, time = diverge(0.01)
    assert "(step 50)" in message and time == 50 * 1e-3, message


def test_arrival_and_settling_terminate_with_the_bonus():
    # A 1 cm sea and the paper's 15 s move under TP-SMC alone: it arrives and settles (at
    # 23.0 s for this seed, when measured).
    ranges = EpisodeRanges(hs=(0.01, 0.01))
    env = ShipCraneEnv(base=default_scenario().replace(duration=25.0), ranges=ranges, settle_time=0.5)
    _, rewards = rollout(env, [np.zeros(3)] * 25000, seed=0)
    assert env.episode.status == "arrived"
    assert rewards[-1] > RewardWeights().arrival - 0.01
    # Not before the planned arrival (15 s) plus the settling time, and not at the time limit.
    assert 15.5 <= env.episode.time < 25.0
    # The message says when and in which band (the default tolerances and this settle time),
    # and the settling began no earlier than the planned arrival (the shaped move's, 21.19 s).
    message = env.episode.message
    assert message.startswith(f"arrived at {env.episode.time} s: "), message
    assert "0.05 m of the target" in message and "0.01 rad for 0.5 s" in message, message
    arrival = float(message.split("planned arrival at ")[1].split(" s")[0])
    assert arrival > 15.0 and arrival + 0.5 <= env.episode.time + 1e-9, message


def test_bad_actions_and_settings_are_refused_with_their_names():
    env = ShipCraneEnv(base=short_base())
    with pytest.raises(oc.InvalidInputError, match="before reset"):
        env.step(np.zeros(3))
    env.reset(seed=0)
    with pytest.raises(oc.InvalidInputError, match=r"action\[1\] = 1.5 is not allowed"):
        env.step(np.array([0.0, 1.5, 0.0]))
    with pytest.raises(oc.InvalidInputError, match=r"action\[0\] = NaN"):
        env.step(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(oc.InvalidInputError, match="must hold real numbers"):
        env.step(np.array([0.1j, 0.0, 0.0]))
    with pytest.raises(oc.InvalidInputError, match="must hold real numbers"):
        env.step(["a", "b", "c"])
    with pytest.raises(oc.InvalidInputError, match=r"action must have shape \(3,\); got \[3, 1\]"):
        env.step(np.zeros((3, 1)))
    env.step([0, 0, 0])  # integers are real numbers
    env.step(np.zeros(3, dtype=np.float32))
    with pytest.raises(oc.InvalidInputError, match=re.escape("ranges.hs")):
        EpisodeRanges(hs=(2.0, 1.0))
    with pytest.raises(oc.InvalidInputError, match="action mode"):
        ActionSettings(mode="torque")
    with pytest.raises(oc.InvalidInputError, match=re.escape("base.control_mode = 'continuous'")):
        ShipCraneEnv(base=short_base(control_mode="continuous"))
    with pytest.raises(oc.InvalidInputError, match=r"base.controller = OpenLoop.*residual"):
        ShipCraneEnv(base=short_base(controller=oc.OpenLoop()))
    with pytest.raises(oc.InvalidInputError, match="Python controller cannot run inside an episode"):
        ShipCraneEnv(
            base=short_base(controller=lambda t, q, qd, r, s: np.zeros(3)),
            action=ActionSettings(mode="force"),
        )
    with pytest.raises(oc.InvalidInputError, match=re.escape("base.hardware")):
        ShipCraneEnv(base=short_base(hardware=oc.hardware.Hardware(measurement_delay=0.002)))
    with pytest.raises(oc.InvalidInputError, match=re.escape("base.ship must be None")):
        ShipCraneEnv(base=short_base(ship=np.zeros(9)))
    with pytest.raises(oc.InvalidInputError, match=re.escape("reward.tracking = -1.0")):
        RewardWeights(tracking=-1)
    with pytest.raises(oc.InvalidInputError, match=re.escape("reward.sway = 'x'")):
        RewardWeights(sway="x")
    with pytest.raises(oc.InvalidInputError, match=re.escape("ranges.gamma = 100")):
        EpisodeRanges(gamma=100)
    with pytest.raises(oc.InvalidInputError, match=re.escape("ranges.tp")):
        EpisodeRanges(tp=(0.1, 5.0))
    # A control period the base controller cannot run at is named, not blamed on the ranges.
    with pytest.raises(
        oc.InvalidInputError, match=r"base cannot run with control_period = 2.0 s: .*control period"
    ):
        ShipCraneEnv(control_period=2.0)
    with pytest.raises(oc.InvalidInputError, match="settle_time = '1'"):
        ShipCraneEnv(settle_time="1")
    with pytest.raises(oc.InvalidInputError, match="threads = 0"):
        ShipCraneVectorEnv(2, threads=0)
    venv = ShipCraneVectorEnv(2, base=short_base(), threads=100)
    assert venv.threads_used is None
    venv.reset(seed=0)
    # More threads than the two environments (or the cores) are not started, and that is said.
    assert 1 <= venv.threads_used <= 2
    with pytest.raises(oc.InvalidInputError, match=r"actions\[1\]\[2\] = -2.0"):
        venv.step(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -2.0]]))
    with pytest.raises(oc.InvalidInputError, match="num_envs"):
        ShipCraneVectorEnv(0)


def test_make_vec_uses_the_rust_vector_env():
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", base=short_base())
    assert isinstance(venv.unwrapped, ShipCraneVectorEnv)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 28)


def linear_policy_returns(weights, seeds, base, action):
    """Returns of the residual policy a = clip(W f) on each seed, f the sway angles and rates
    (one vector environment: every candidate meets the same seas)."""
    n = len(weights)
    venv = ShipCraneVectorEnv(n * len(seeds), base=base, action=action)
    obs, _ = venv.reset(seed=[s for _ in range(n) for s in seeds])
    w = np.repeat(np.asarray(weights), len(seeds), axis=0)
    total = np.zeros(len(w))
    alive = np.ones(len(w), dtype=bool)
    for _ in range(round(base.duration / base.dt)):
        features = obs[:, [3, 4, 8, 9]]
        actions = np.clip(np.einsum("nij,nj->ni", w, features), -1, 1)
        obs, r, term, trunc, _ = venv.step(actions)
        total += np.where(alive, r, 0.0)
        alive &= ~(term | trunc)
        if not alive.any():
            break
    return total.reshape(n, len(seeds)).mean(axis=1)


def test_a_cross_entropy_search_improves_the_return():
    # TP-PD with a linear residual on the sway (TP-SMC would reject a residual as the matched
    # disturbance it is built to reject). The search starts at W = 0 (TP-PD itself); on the
    # same seas it finds a residual that scores 4 % better (measured: -4.152 to -3.988).
    base = short_base(duration=4.0, controller=oc.TPPD())
    action = ActionSettings(scale=(2e4, 2e4, 2e4))
    seeds = [0, 1]
    rng = np.random.default_rng(0)
    mean, std = np.zeros((3, 4)), np.full((3, 4), 5.0)
    start = linear_policy_returns([mean], seeds, base, action)[0]
    for _ in range(4):
        candidates = mean + std * rng.standard_normal((12, 3, 4))
        returns = linear_policy_returns(candidates, seeds, base, action)
        elite = candidates[np.argsort(returns)[-3:]]
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.05
    final = linear_policy_returns([mean], seeds, base, action)[0]
    assert final > start + 0.02 * abs(start), (start, final)


def test_a_vector_reset_without_a_seed_keeps_each_generator_running():
    base = short_base(duration=0.3)
    first, second = ShipCraneVectorEnv(3, base=base), ShipCraneVectorEnv(3, base=base)
    for v in (first, second):
        v.reset(seed=3)
        v.reset()
    names = [s.name for s in first.scenarios]
    assert names == [s.name for s in second.scenarios]  # reproducible
    for i in range(3):  # and what a single environment does: reset(seed=3 + i), then reset()
        env = ShipCraneEnv(base=base)
        env.reset(seed=3 + i)
        env.reset()
        assert env.scenario.name == names[i]
    first.reset(seed=[None, 7, None])
    env = ShipCraneEnv(base=base)
    env.reset(seed=7)
    assert first.scenarios[1].name == env.scenario.name
    with pytest.raises(oc.InvalidInputError, match="seed = True"):
        first.reset(seed=True)


def test_a_refused_vector_step_changes_nothing():
    # Environment 0 diverges at once (1e200 N on the trolley), environment 1 runs on; then a step
    # with a bad action for environment 1 is refused, and its retry autoresets environment 0
    # with the episode it would have had without the refusal.
    action = ActionSettings(mode="force", scale=(1e3, 1e200, 4e5))
    a, b = (ShipCraneVectorEnv(2, base=short_base(), action=action) for _ in range(2))
    push = np.array([[0.0, 1.0, -0.5], [0.0, 0.0, -0.5]])
    for v in (a, b):
        v.reset(seed=5)
        for _ in range(100):
            terminated = v.step(push)[2]
            if terminated[0]:
                break
        assert terminated[0] and not terminated[1]
    with pytest.raises(oc.InvalidInputError, match=r"actions\[1\]\[2\] = 7.0"):
        a.step(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 7.0]]))
    oa = a.step(np.zeros((2, 3)))[0]
    ob = b.step(np.zeros((2, 3)))[0]
    assert np.array_equal(oa, ob)
    assert [s.name for s in a.scenarios] == [s.name for s in b.scenarios]


def test_fixing_one_range_leaves_the_other_draws_of_a_seed():
    free, fixed = (
        ShipCraneEnv(base=short_base()),
        ShipCraneEnv(base=short_base(), ranges=EpisodeRanges(hs=(1.0, 1.0))),
    )
    free.reset(seed=0)
    fixed.reset(seed=0)
    assert free.scenario.name.split("Tp=")[1] == fixed.scenario.name.split("Tp=")[1]  # Tp, heading, sea seed
    assert free.scenario.plant.payload_mass == fixed.scenario.plant.payload_mass


def test_a_last_period_cut_short_by_the_time_limit_is_scored_for_its_length():
    # 3 s at a 7 ms period: 428 whole periods and a last one of 4 ms. Only the effort term:
    # r = -T |a|^2 with |a|^2 = 0.25.
    base = short_base(control_period=0.007)
    env = ShipCraneEnv(base=base, reward=RewardWeights(tracking=0, sway=0, effort=1, arrival=0, divergence=0))
    _, rewards = rollout(env, [np.array([0.5, 0.0, 0.0])] * 500, seed=0)
    assert len(rewards) == 429
    np.testing.assert_allclose(rewards[:-1], -0.007 * 0.25, rtol=1e-12)
    np.testing.assert_allclose(rewards[-1], -0.004 * 0.25, rtol=1e-9)  # 4 steps of 1 ms summed


def test_an_environment_pickles_between_episodes_and_says_why_not_during_one():
    import pickle

    env = ShipCraneEnv(base=short_base())
    copy = pickle.loads(pickle.dumps(env))
    assert copy.observation_space == env.observation_space
    env.reset(seed=0)
    with pytest.raises(TypeError, match="in the middle of an episode cannot be pickled"):
        pickle.dumps(env)


def test_an_episode_on_a_measured_record_is_the_simulators_run():
    # The core's Episode directly (the environment draws its own sea): a measured record is
    # resumed between periods at its last interval, and gives the whole run's numbers.
    from offshore_crane import _core, sea
    from offshore_crane.runs import describe

    rec = sea.read_ship_motion_csv(
        sea.EXAMPLE_FILE, heave="heave_cm", roll="roll_deg", pitch="pitch_deg", length_unit="cm"
    )
    s = short_base(duration=5.0).replace(ship=rec, record_every=0)
    ep = _core.Episode(
        describe(s), residual=True, action_scale=np.ones(3), reward=RewardWeights().vector(), settle_time=1.0
    )
    q = [ep.q]
    while ep.status == "running":
        ep.step(np.zeros(3))
        q.append(ep.q)
    assert ep.status == "time_limit"
    assert ep.message.startswith(
        "the time limit (5000 steps of 0.001 s, to 5 s) came before the crane settled"
    ), ep.message
    assert np.array_equal(np.array(q), oc.simulate(s.replace(record_every=1)).q)


STEP_UNTIL_INTERRUPTED = textwrap.dedent(
    """
    import os, signal, sys, threading, time
    signal.signal(signal.SIGINT, signal.default_int_handler)  # as a terminal session has it
    import numpy as np
    import offshore_crane as oc
    from offshore_crane.envs import ShipCraneEnv
    from offshore_crane.envs.vector import ShipCraneVectorEnv
    # One control period of 40 s at dt = 20 us: 2 000 000 integrator steps a call (0.5 s on an
    # AMD EPYC at 0.25 us a step; 400 000 steps, the first choice, ended before the signal
    # there). TP-PD: a sliding-mode law refuses a period this long (lambda T must be below 2).
    base = oc.Scenario(controller=oc.TPPD(), move=oc.Move(), duration=80.0, dt=2e-5, control_period=40.0,
                       motion_reference_unit=True)
    kind = sys.argv[1]
    if kind == "single":
        env, action = ShipCraneEnv(base=base), np.zeros(3)
    elif kind == "uneven":
        # The calling thread's share (episodes 0 and 1) diverges at once under 1e200 N; the pool's
        # runs its whole period: the caller must go on checking for signals while it waits.
        from offshore_crane.envs import ActionSettings
        force = ActionSettings(mode="force", scale=(1e3, 1e200, 4e5))
        env = ShipCraneVectorEnv(num_envs=4, base=base, threads=2, action=force)
        action = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    else:
        env, action = ShipCraneVectorEnv(num_envs=4, base=base, threads=int(kind)), np.zeros((4, 3))
    env.reset(seed=3)
    # Not a multiple of the main thread's 100 ms signal checks, so that the wait is a real one.
    threading.Timer(0.137, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    t = time.perf_counter()
    try:
        env.step(action)
        print("not interrupted")
    except KeyboardInterrupt:
        late = time.perf_counter() - t - 0.137
        try:
            env.step(action)
            again = "stepped"
        except oc.InvalidInputError as e:
            again = "refused:" + str(e).replace(" ", "_")
        env.reset(seed=4)
        obs = env.step(action)[0]
        print("interrupted", f"{late:.3f}", bool(np.all(np.isfinite(obs))), again)
    """
)


@pytest.mark.parametrize("kind", ["single", "1", "2", "uneven"])
def test_ctrl_c_stops_an_environment_step_promptly_and_leaves_it_resettable(kind):
    # A step of 2 000 000 integrator steps (0.5 s and more) polls for Ctrl-C as a run does.
    p = subprocess.run(
        [sys.executable, "-c", STEP_UNTIL_INTERRUPTED, kind], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr
    words = p.stdout.split()
    assert words[0] == "interrupted", p.stdout
    # The bound. Measured 30 to 86 ms on the calling thread (Python's main thread, which
    # checks for signals every 100 ms); on two threads the calling thread steps a share of the
    # episodes and checks as often.
    assert float(words[1]) < 0.2, p.stdout
    assert words[2] == "True" and words[3].startswith("refused:") and "(stopped)" in words[3], p.stdout


INTERRUPT_SHORT_CALLS = textwrap.dedent(
    """
    import os, signal, subprocess, time
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import numpy as np
    import offshore_crane as oc
    from offshore_crane import _core
    from offshore_crane.envs import default_scenario
    from offshore_crane.runs import describe
    # 32-step periods of the MPC sampling every step (about 0.6 ms a call, with the GIL held): a
    # signal nearly always arrives during a call, which must then end its episode ("stopped").
    # The episodes are made before the signals start (making one takes milliseconds).
    s = default_scenario().replace(duration=600.0, move=oc.Move(duration=2.0), controller=oc.MPC(),
                                   control_period=0.032)
    d = describe(s)
    spare = [_core.Episode(d, residual=True, action_scale=np.ones(3), reward=np.ones(5), settle_time=1e9)
             for _ in range(60)]
    ep, a = spare.pop(), np.zeros(3)
    counts = {"stopped": 0, "advanced_running": 0, "not_advanced": 0, "outside": 0}
    deadline = time.monotonic() + 3.0
    # The first signal 0.2 s on, when the loop below has long started.
    subprocess.Popen(["bash", "-c", f"sleep 0.2; for i in $(seq 20); do sleep 0.05; kill -INT {os.getpid()}; done"])
    while time.monotonic() < deadline:
        # The whole stepping loop inside the try: a signal is taken at a loop's backward jump too.
        inside = False
        try:
            while time.monotonic() < deadline:
                if ep.status != "running":
                    ep = spare.pop()
                seen, inside = ep.time, True
                ep.step(a)
                inside = False
        except KeyboardInterrupt:
            if not inside:
                counts["outside"] += 1  # taken in this loop's own Python, not in a step
            elif ep.status == "stopped":
                counts["stopped"] += 1
            elif ep.time > seen:
                counts["advanced_running"] += 1
            else:
                counts["not_advanced"] += 1
    print(counts["stopped"], counts["advanced_running"], counts["not_advanced"], counts["outside"])
    """
)


def test_ctrl_c_during_a_short_call_ends_the_episode_it_stepped():
    # A call of at most 32 integrator steps keeps the GIL and is not polled; a signal that arrived
    # during it is taken when it returns, and the episode it stepped must end ("stopped"): the
    # caller never got that period's result. Without that check nearly every interrupt left the
    # episode a period ahead and running (measured 56 of 60 with one-step MPC periods).
    p = subprocess.run(
        [sys.executable, "-c", INTERRUPT_SHORT_CALLS], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr
    stopped, advanced, _, _ = (int(w) for w in p.stdout.split())
    # A signal between the check and the call's return is Python's to take at its next
    # instruction: a window of some hundred ns against a 0.6 ms call.
    assert stopped >= 15 and advanced <= 1, p.stdout


def test_the_batch_counts_the_episodes_its_last_step_ended():
    from offshore_crane import _core
    from offshore_crane.runs import describe

    # 5 ms episodes of 1 ms periods: the fifth step ends all of them (the time limit).
    base = short_base(duration=0.005)

    def episode_of(s):
        return _core.Episode(
            describe(s),
            residual=True,
            action_scale=np.ones(3),
            reward=RewardWeights().vector(),
            settle_time=1.0,
        )

    batch = _core.EpisodeBatch([episode_of(base) for _ in range(3)], 1)
    for _ in range(4):
        batch.step(np.zeros((3, 3)))
        assert batch.ended == 0
    _, _, terminated, truncated = batch.step(np.zeros((3, 3)))
    assert batch.ended == int(np.sum(terminated | truncated)) == 3
    with pytest.raises(oc.InvalidInputError, match="has ended"):
        batch.step(np.zeros((3, 3)))
    assert batch.ended == 3  # a refused step leaves the count
    assert batch.ended_mask().tolist() == [True, True, True]
    batch.set(0, episode_of(base))
    _, _, terminated, truncated = batch.step(np.zeros((3, 3)), np.array([False, True, True]))
    assert batch.ended == 0 and not (terminated | truncated).any()
    assert batch.ended_mask().tolist() == [False, False, False]


STOP_WHEN_ALL_END_TOGETHER = textwrap.dedent(
    """
    import os, signal, threading
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import numpy as np
    import offshore_crane as oc
    from offshore_crane.envs import ShipCraneVectorEnv, default_scenario
    # Every episode ends at the same step (10 periods of 50 ms, 500 steps of 0.1 ms each: a call
    # lasts milliseconds, so the signal is nearly always taken inside one): the step after it
    # autoresets all.
    base = default_scenario().replace(duration=0.5, move=oc.Move(duration=0.3), dt=1e-4)
    exercised = 0
    for attempt in range(5):
        env = ShipCraneVectorEnv(num_envs=8, threads=2, base=base)
        a = np.zeros((8, 3))
        env.reset(seed=attempt)
        threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        try:
            while True:
                env.step(a)
        except KeyboardInterrupt:
            pass
        if {env._batch.status(i)[0] for i in range(8)} != {"stopped"}:
            continue  # the signal was taken in Python between two steps: nothing was stopped
        exercised += 1
        try:
            env.step(a)
            print("accepted")
        except oc.InvalidInputError as e:
            assert "(stopped)" in str(e), e
        env.reset(seed=attempt)
        env.step(a)
    print("exercised", exercised)
    """
)


def test_a_vector_step_after_ctrl_c_is_refused_even_when_every_episode_had_just_ended():
    # The autoreset mask lives with the batch: a copy in Python went stale when the interrupt
    # left a step behind, and the next step autoreset the stopped episodes without a word
    # (found by a new user's trial).
    p = subprocess.run(
        [sys.executable, "-c", STOP_WHEN_ALL_END_TOGETHER], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr
    assert "accepted" not in p.stdout and int(p.stdout.split()[-1]) >= 1, p.stdout


def test_the_episode_reports_the_force_it_held():
    """``Episode.force`` is the force held over the last period: zero before the first step, the
    scaled action with whole forces, the base controller's sample plus the scaled action with a
    residual (two episodes of one seed share the base's first sample)."""
    action = np.array([0.5, -0.5, 0.1])
    env = ShipCraneEnv(base=short_base(), action=ActionSettings(mode="force"))
    env.reset(seed=1)
    np.testing.assert_array_equal(env.episode.force, np.zeros(3))
    env.step(action)
    np.testing.assert_array_equal(env.episode.force, action * np.array(env.action.scale))
    env.step(np.zeros(3))
    np.testing.assert_array_equal(env.episode.force, np.zeros(3))
    residual = ShipCraneEnv(base=short_base(), action=ActionSettings(mode="residual"))
    residual.reset(seed=1)
    free = ShipCraneEnv(base=short_base(), action=ActionSettings(mode="residual"))
    free.reset(seed=1)
    residual.step(action)
    free.step(np.zeros(3))
    # The same first sample of the base controller, plus the scaled action on one of them.
    np.testing.assert_allclose(
        residual.episode.force - free.episode.force,
        action * np.array(residual.action.scale),
        rtol=1e-12,
        atol=1e-9,
    )
    assert np.abs(free.episode.force).max() > 1e5  # the base holds the load
