"""Claims and exercises of lessons 11 (lab) and 12 (exercises), batch D.

* every answer key of lesson 12 is recomputed with the rlf kernels: the fixed answers typed into
  the metadata, and the library solvers of the randomised exercises (for many student ids);
* both sides of every graded exercise: the instructor build earns every non-rubric point, the
  student build none, and a plausible wrong answer fails;
* numbers stated in the prose of both lessons;
* lesson 11's lander: the API, the reward structure and that the solved threshold is reachable.
"""

from __future__ import annotations

import ast
import copy
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from rlf.envs import GridWorld, tabular_model
from rlf.grading import rng_for
from rlf.judge.assign import assign_all
from rlf.judge.judge import grade_submission
from rlf.grading.generators import discounted_return_params, q_learning_params, return_from_params, td0_params
from rlf.judge.solvers import (
    double_dqn_targets, q_learning_updates, return_from, rewards_to_go, td0_update,
)
from rlf.judge.metadata import NOTEBOOK_RLF_KEYS, exercise_specs
from rlf.nn import Categorical, numerical_gradient
from rlf.tabular import (
    discounted_return, policy_evaluation_exact, q_from_v, q_learning_update, softmax_probs,
    value_iteration,
)

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import load_lesson  # noqa: E402

STUDENTS = [f"s{n:07d}" for n in range(40)] + ["demo-student"]


def _lesson(stem: str) -> dict:
    return load_lesson(ROOT / "lessons" / f"{stem}.md")


def _for_grading(nb: dict) -> dict:
    nb = copy.deepcopy(nb)
    meta = nb["metadata"]["rlf"]
    for k in list(meta):
        if k not in NOTEBOOK_RLF_KEYS:
            del meta[k]
    return nb


def _specs(stem: str) -> dict:
    return {s["id"]: s for _, s in exercise_specs(_lesson(stem))}


def _text(stem: str) -> str:
    return (ROOT / "lessons" / f"{stem}.md").read_text(encoding="utf-8")


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _q_row() -> list[float]:
    """The Q row of exercise A4, as lesson 12's cell defines it."""
    m = re.search(r"^q_row = (\[[^\]]*\])$", _cell_source("12-exercises", "q_row = ["), re.M)
    return [float(x) for x in ast.literal_eval(m.group(1))]


def _cell_source(stem: str, needle: str) -> str:
    for c in _lesson(stem)["cells"]:
        src = "".join(c["source"])
        if c["cell_type"] == "code" and needle in src:
            return src
    raise AssertionError(f"no code cell of {stem} contains {needle!r}")


# ── lesson 12: fixed answers typed into the metadata, recomputed ────────────
def test_fixed_answers_match_the_kernels() -> None:
    import gymnasium as gym

    spec = _specs("12-exercises")
    # A4b: Boltzmann with tau = 1 on the lesson's Q row, probability of action 1. The key is the
    # exact value: the rounded 0.449 let 0.4485 pass with only 1.4e-5 to spare under 3-figure sigfig.
    q_row = _q_row()
    assert q_row == [2.0, 1.8, -3.0]
    assert "temperature τ = 1.0, what is the probability that Boltzmann exploration picks action 1" in _flat(
        _text("12-exercises"))
    assert spec["s12-a4b"]["answer"] == pytest.approx(softmax_probs(q_row, 1.0)[1], rel=1e-12)
    # B3: Q_pi(14, RIGHT) of the uniform policy on FrozenLake, gamma 0.9
    lake = gym.make("FrozenLake-v1").unwrapped
    m = tabular_model(lake)
    v = policy_evaluation_exact(m, np.full((16, 4), 0.25), 0.9)
    assert spec["s12-b3"]["answer"] == pytest.approx(q_from_v(m, v, 0.9)[14, 2], abs=1e-5)
    # B3b: the optimal action in state 0 for gamma 0.99 is LEFT (index 0)
    q_star = value_iteration(m, 0.99, theta=1e-12).q
    assert spec["s12-b3b"]["answer"] == [int(np.argmax(q_star[0]))] == [0]
    # B5 / B5b: the baseline term and the exact policy gradient of the softmax example
    theta, r, b = np.array([0.5, -0.2, 0.1, 0.0]), np.array([1.0, 0.0, 2.0, -1.0]), 3.0
    dist = Categorical(theta[None])
    pi = dist.probs[0]
    baseline_term = sum(pi[a] * dist.log_prob_grad(np.array([a]), np.array([b]))[0] for a in range(4))
    grad = sum(pi[a] * dist.log_prob_grad(np.array([a]), np.array([r[a] - b]))[0] for a in range(4))
    assert np.allclose(spec["s12-b5"]["answer"], baseline_term, atol=1e-12)
    assert np.allclose(spec["s12-b5b"]["answer"], grad, atol=1e-7)
    # ... which is also the finite-difference gradient of J = sum_a pi(a) r(a)
    th = theta.copy()
    fd = numerical_gradient(lambda: float(np.exp(th) @ r / np.exp(th).sum()), th)
    assert np.allclose(grad, fd, atol=1e-6)
    # B6b: semi-gradient of (y - theta.phi)^2 with y frozen
    theta6, phi = np.array([0.5, -1.0, 2.0]), np.array([1.0, 2.0, 0.0])
    y = 1.0 + 0.9 * max(theta6 @ np.array([0.0, 1.0, 1.0]), theta6 @ np.array([1.0, 0.0, 1.0]))
    th6 = theta6.copy()
    semi = numerical_gradient(lambda: float((y - th6 @ phi) ** 2), th6)
    assert np.allclose(spec["s12-b6b"]["answer"], semi, atol=1e-5)
    # B8: alpha_n = c n^-p satisfies Robbins-Monro iff 1/2 < p <= 1 (1/sqrt(n): p = 1/2 fails)
    exponents = [1.0, 0.0, 2.0, 0.5, 0.7, 1.0]        # in option order; 10/(n+100) ~ 10/n
    assert spec["s12-b8"]["answer"] == [i for i, p in enumerate(exponents) if 0.5 < p <= 1.0]
    # B8b: smallest k with 10 * 0.9^k <= 0.01
    k = spec["s12-b8b"]["answer"]
    assert 10 * 0.9**k <= 0.01 < 10 * 0.9 ** (k - 1) and k == 66


# ── lesson 12: the randomised exercises' solvers agree with the kernels ─────
def _chain(rewards) -> GridWorld:
    n = len(rewards)
    return GridWorld(["S" + "." * (n - 1) + "G"], actions=("right",), step_cost=0.0,
                     goal_reward=float(rewards[-1]),
                     cell_rewards={(0, k): float(rewards[k - 1]) for k in range(1, n)})


@pytest.mark.parametrize("student", STUDENTS)
def test_randomised_solvers_agree_with_the_kernels(student: str) -> None:
    spec = _specs("12-exercises")
    # B1: V* of the chain = rewards-to-go = value iteration on the chain as a GridWorld
    assert spec["s12-b1"]["solver"] == "rlf.judge.solvers:rewards_to_go"
    p = discounted_return_params(rng_for(student, "s12-b1"))
    vi = value_iteration(tabular_model(_chain(p["rewards"])), p["gamma"], theta=1e-13)
    assert np.allclose(rewards_to_go(p["rewards"], p["gamma"]), vi.v[: len(p["rewards"])], atol=1e-9)
    # B2: the reference solver = three calls of rlf.tabular.q_learning_update
    p = q_learning_params(rng_for(student, "s12-b2"))
    q = np.array(p["Q"], dtype=float)
    assert q.shape == (4, 4) and len(p["transitions"]) == 3      # "all 16 entries", "three transitions"
    for s, a, r, s2, done in p["transitions"]:
        q_learning_update(q, s, a, r, s2, done, p["alpha"], p["gamma"])
    assert np.allclose(q_learning_updates(**p), q)
    # B4: G_t from r_{t+1} on = the kernel's discounted return of the rewards after step t, and
    # never G_0 (the kernel called on all the rewards is not the answer)
    assert spec["s12-b4"]["solver"] == "rlf.judge.solvers:return_from"
    p = return_from_params(rng_for(student, "s12-b4"))
    assert 1 <= p["t"] < len(p["rewards"])
    assert return_from(**p) == pytest.approx(discounted_return(p["rewards"][p["t"]:], p["gamma"]))
    assert return_from(**p) == pytest.approx(
        sum(p["gamma"] ** k * r for k, r in enumerate(p["rewards"][p["t"]:])))
    # B6: TD(0) = one gradient step of size alpha/2 on (y - theta_s)^2 with y held fixed
    p = td0_params(rng_for(student, "s12-b6"))
    theta = np.array(p["V"], dtype=float)
    y = p["r"] + (0.0 if p["done"] else p["gamma"] * theta[p["s_next"]])
    th = theta.copy()
    g = numerical_gradient(lambda: float((y - th[p["s"]]) ** 2), th)
    assert np.allclose(td0_update(**p), theta - p["alpha"] / 2 * g, atol=1e-6)


def test_c2_cases_are_double_dqn_targets() -> None:
    spec = _specs("12-exercises")["s12-c2"]
    assert spec["solver"] == "rlf.judge.solvers:double_dqn_targets"
    assert len(spec["hidden_cases"]) >= 5
    assert any("next_q_online" not in c["kwargs"] for c in spec["hidden_cases"])
    assert any(1.0 in c["kwargs"]["terminated"] for c in spec["hidden_cases"])
    for case in spec["cases"] + spec["hidden_cases"]:
        kw = {k: (np.array(v, dtype=float) if isinstance(v, list) else v) for k, v in case["kwargs"].items()}
        y = double_dqn_targets(**kw)
        # Double DQN never exceeds the plain max of the target net
        plain = double_dqn_targets(**{k: v for k, v in kw.items() if k != "next_q_online"})
        assert np.all(y <= plain + 1e-12)


# ── lesson 12: prose numbers ─────────────────────────────────────────────────
def test_exercises_prose_numbers() -> None:
    text = _flat(_text("12-exercises"))
    # A4: the prose's "once in N steps" is 1 / P(bad action) under the cell's epsilon and Q row
    src = _cell_source("12-exercises", "q_row = [")
    eps = float(re.search(r"^eps = ([0-9.]+)$", src, re.M).group(1))
    q_row = _q_row()
    p_bad = eps / len(q_row)  # the random pick is over all actions; the bad one is never greedy
    assert int(np.argmax(q_row)) != int(np.argmin(q_row))
    once_in = int(re.search(r"ε-greedy tries the terrible action 2 once in (\d+) steps", text).group(1))
    assert once_in == pytest.approx(1 / p_bad)
    # A5: the option, the model answer and the prose all give 1/(1 - gamma) for gamma = 0.99
    a5 = _specs("12-exercises")["s12-a5"]
    option = next(o for o in a5["options"] if "roughly cares about" in o)
    g, steps = map(float, re.search(r"gamma = ([0-9.]+) the agent roughly cares about the next (\d+) steps", option).groups())
    assert a5["options"].index(option) in a5["answer"]
    assert steps == pytest.approx(1 / (1 - g))
    assert f"({steps:.0f} steps for gamma = {g})" in text
    # C2: the max of 6 independent N(0, 1) has mean "about 1.27"
    x = np.linspace(-10, 10, 200_001)
    phi = np.exp(-x * x / 2) / math.sqrt(2 * math.pi)
    cdf = np.cumsum(phi) * (x[1] - x[0])
    e_max = float(np.sum(x * 6 * phi * cdf**5) * (x[1] - x[0]))
    assert e_max == pytest.approx(1.27, abs=0.005)
    # B1 / B2 / B4 chapter values are asserted in test_tabular_chapter_numbers.py; the C4
    # layout is rlf.envs.five_by_five's
    from rlf.envs import five_by_five

    assert list(five_by_five().layout) == ["S....", ".#.X.", ".#...", ".X.#.", "....G"]
    assert "LAYOUT = [\"S....\",\n          \".#.X.\"," in _cell_source("12-exercises", "LAYOUT = [")


# ── both sides of every graded exercise ─────────────────────────────────────
def _replace_answer(nb: dict, grade_id: str, source: str) -> dict:
    nb = copy.deepcopy(nb)
    for c in nb["cells"]:
        if (c["metadata"].get("nbgrader") or {}).get("grade_id") == grade_id:
            c["source"] = source
            return nb
    raise AssertionError(grade_id)


WRONG_12 = {
    "s12-c1": ("s12-c1", '''
def sarsa_update(q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * q[s_next].max()     # Q-learning, not SARSA
    delta = float(target - q[s, a])
    q[s, a] += alpha * delta
    return delta
'''),
    "s12-c2": ("s12-c2", '''
def double_dqn_targets(rewards, terminated, next_q_target, gamma, next_q_online=None):
    q = np.asarray(next_q_target if next_q_online is None else next_q_online)   # online evaluates
    return np.asarray(rewards) + gamma * (1 - np.asarray(terminated)) * q.max(axis=1)
'''),
    "s12-c3": ("s12-c3", '''
def actor_critic_grads(logits, actions, rewards, values, next_values, terminated, gamma):
    adv = rewards + gamma * next_values - values                  # bootstraps through terminals
    z = np.exp(logits - logits.max(axis=1, keepdims=True)); pi = z / z.sum(axis=1, keepdims=True)
    onehot = np.eye(logits.shape[1])[np.asarray(actions, dtype=np.intp)]
    b = len(actions)
    return adv, -(adv / b)[:, None] * (onehot - pi), -2.0 * adv / b
'''),
    "s12-c4": ("s12-c4", '''
class MyGridWorld:
    MOVES = {0: (0, -1), 1: (1, 0), 2: (0, 1), 3: (-1, 0)}
    def __init__(self, layout=LAYOUT, step_cost=-1.0, goal_reward=10.0, penalty=-5.0):
        self.layout, self.ncol, self.nrow = list(layout), len(layout[0]), len(layout)
        self.step_cost, self.goal_reward, self.penalty = step_cost, goal_reward, penalty
        self.n_states = self.nrow * self.ncol
        self.start = "".join(self.layout).index("S"); self.s = self.start
    def reset(self):
        self.s = self.start
        return self.s
    def step(self, action):
        row, col = divmod(self.s, self.ncol)
        dr, dc = self.MOVES[int(action)]
        r2, c2 = row + dr, col + dc
        if not (0 <= r2 < self.nrow and 0 <= c2 < self.ncol) or self.layout[r2][c2] == "#":
            return self.s, 0.0, False, {}                         # bumping is free: wrong
        self.s = r2 * self.ncol + c2
        ch = self.layout[r2][c2]
        return self.s, {"G": self.goal_reward, "X": self.penalty}.get(ch, self.step_cost), ch == "G", {}
'''),
}


@pytest.fixture(scope="module")
def assigned_12(tmp_path_factory):
    import os

    import matplotlib

    matplotlib.use("Agg")
    old = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("s12"))
    try:
        yield assign_all(_for_grading(_lesson("12-exercises")), name="12-exercises.md")
    finally:
        os.chdir(old)


@pytest.mark.slow
def test_exercises_instructor_full_marks_student_none(assigned_12) -> None:
    res = assigned_12
    full = grade_submission(res.master, res.instructor, "demo-student")
    auto = [r for r in full.results if r.kind != "rubric"]
    rubric = [r for r in full.results if r.kind == "rubric"]
    assert len(auto) == 23 and len(rubric) == 8
    assert all(r.points == r.max_points for r in auto), [(r.grade_id, r.feedback) for r in auto if r.points < r.max_points]
    assert {r.exercise for r in rubric} == {"s12-b7", "s12-d1", "s12-d2", "s12-d3",
                                           "s12-r1", "s12-r2", "s12-r3", "s12-r4"}
    blank = grade_submission(res.master, res.student, "demo-student")
    assert blank.points == 0


@pytest.mark.slow
def test_exercises_other_student_gets_other_numbers_and_full_marks(assigned_12) -> None:
    # the instructor solutions compute from params(), so they are right for any student id
    nb = _replace_answer(assigned_12.instructor, "s12-id", 'set_student("s7654321")\n')
    rep = grade_submission(assigned_12.master, nb, "s7654321")
    auto = [r for r in rep.results if r.kind != "rubric"]
    assert all(r.points == r.max_points for r in auto), [(r.grade_id, r.feedback) for r in auto if r.points < r.max_points]
    assert return_from_params(rng_for("s7654321", "s12-b4")) != return_from_params(
        rng_for("demo-student", "s12-b4"))


@pytest.mark.slow
@pytest.mark.parametrize("exercise", sorted(WRONG_12))
def test_exercises_wrong_code_fails_hidden_tests(assigned_12, exercise: str) -> None:
    graded_cell, source = WRONG_12[exercise]
    nb = _replace_answer(assigned_12.instructor, exercise, source)
    rep = grade_submission(assigned_12.master, nb, "demo-student")
    (res,) = [r for r in rep.results if (r.grade_id or r.exercise) == graded_cell]
    assert res.points < res.max_points, res.feedback


@pytest.mark.slow
def test_exercises_wrong_numbers_and_options_fail(assigned_12) -> None:
    nb = assigned_12.instructor
    wrong = {
        "s12-b1": 'ans_b1 = [sum(p_b1["rewards"])] * len(p_b1["rewards"])   # no discounting\n',
        "s12-b2": 'ans_b2 = np.array(p_b2["Q"])                              # no update\n',
        # G_0 where G_t is asked: the indexing slip, and what the library's one call gives
        "s12-b4": 'ans_b4 = discounted_return(p_b4["rewards"], p_b4["gamma"])\n',
        "s12-b6": 'ans_b6 = np.array(p_b6["V"]) + 1.0\n',
        "s12-b5": 'ans_b5 = pi_b5 * b_b5\n',
        "s12-b8b": 'ans_b8b = 65\n',
        "s12-a3b": 'ans_a3b = label_for("s12-a3b", 1)\n',
        "s12-a1": 'ans_a1 = [label_for("s12-a1", i) for i in (4, 5, 6)]\n',
    }
    for grade_id, src in wrong.items():
        nb = _replace_answer(nb, grade_id, src + f'check("{grade_id}", ans_{grade_id.split("-")[1]})\n')
    rep = grade_submission(assigned_12.master, nb, "demo-student")
    by_id = {r.exercise: r for r in rep.results}
    for grade_id in wrong:
        assert by_id[grade_id].points == 0, (grade_id, by_id[grade_id].feedback)


# ── lesson 11: the lander and the rubric ─────────────────────────────────────
def _lander_namespace() -> dict:
    import gymnasium as gym
    from gymnasium import spaces

    ns = {"np": np, "gym": gym, "spaces": spaces}
    exec(_cell_source("11-lab-lander", "class MiniLander").replace("import matplotlib.pyplot as plt", ""), ns)
    src = _cell_source("11-lab-lander", "def heuristic")
    exec(src.split("check_env(MiniLander())")[0], ns)           # heuristic(), without the checker
    exec("def evaluate" + src.split("def evaluate", 1)[1].split("baselines = ")[0], ns)
    return ns


def test_lander_api_and_reward_structure() -> None:
    from gymnasium.utils.env_checker import check_env

    ns = _lander_namespace()
    env = ns["MiniLander"]()
    check_env(env, skip_render_check=True)
    assert env.observation_space.shape == (8,) and env.action_space.n == 4
    obs, _ = env.reset(seed=0)
    o2, _ = ns["MiniLander"]().reset(seed=0)
    assert np.array_equal(obs, o2), "reset(seed) is reproducible"
    # doing nothing crashes with reward -100 on the last step
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(0)
        done = term or trunc
    assert term and info["event"] == "crash" and r == -100.0
    # firing the main engine costs 0.3 on top of the shaping change; a side engine 0.03
    env.reset(seed=1)
    before = env.prev_shaping
    _, r_main, *_ = env.step(2)
    assert r_main == pytest.approx(env.prev_shaping - before - 0.3)
    before = env.prev_shaping
    _, r_side, *_ = env.step(1)
    assert r_side == pytest.approx(env.prev_shaping - before - 0.03)


def test_lander_prose_numbers() -> None:
    ns = _lander_namespace()
    rets, events = ns["evaluate"](lambda o, rng: ns["heuristic"](o))
    assert rets.mean() >= 200, "the hand-written controller shows the threshold is reachable"
    rets_nothing, ev_nothing = ns["evaluate"](lambda o, rng: 0)
    assert ev_nothing == {"crash": 30} and rets_nothing.mean() < 0
    env = ns["MiniLander"]()
    assert env.max_steps == 200 and env.DT == 0.1           # "10 steps a second, 200 steps"
    assert (env.SAFE_VY, env.SAFE_VX, env.SAFE_ANGLE) == (0.6, 0.5, 0.4)
    assert env.PAD_HALF_WIDTH == 0.2
    obs, _ = env.reset(seed=3)
    assert obs[1] == pytest.approx(1.4)


def test_lab_rubric_is_the_chapters() -> None:
    spec = _specs("11-lab-lander")
    main = [spec[f"s11-r{i}"]["points"] for i in range(1, 7)]
    assert main == [30, 20, 15, 15, 10, 10] and sum(main) == 100
    assert [spec[f"s11-x{i}"]["points"] for i in range(1, 4)] == [20, 20, 20]
    assert all(s["kind"] == "rubric" for s in spec.values())


@pytest.mark.slow
def test_lab_builds_and_grades_as_manual_only(tmp_path, monkeypatch) -> None:
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    nb = _for_grading(_lesson("11-lab-lander"))
    # do not train here: the grading plan needs the cells, not their results
    for c in nb["cells"]:
        src = "".join(c["source"])
        if c["cell_type"] == "code" and ("train_with_live_view(" in src or "res.model" in src
                                         or "greedy(" in src or "running_mean(y" in src):
            c["source"] = "pass\n"
    res = assign_all(nb, name="11-lab-lander.md")
    rep = grade_submission(res.master, res.instructor, "demo-student")
    assert rep.results and all(r.status == "manual" for r in rep.results)


@pytest.mark.parametrize("stem", ["11-lab-lander", "12-exercises"])
def test_grading_cells_do_not_need_matplotlib(stem: str) -> None:
    # The browser grader's kernel has no matplotlib: locked setup cells and any cell whose names
    # answer or test cells need must not import it (plotting cells may; their errors are ignored).
    for c in _lesson(stem)["cells"]:
        meta = c["metadata"].get("nbgrader") or {}
        if c["cell_type"] == "code" and meta.get("locked") or (c["metadata"].get("rlf") or {}).get("kind") in (
                "tests", "hidden-tests"):
            assert "matplotlib" not in "".join(c["source"]), meta.get("grade_id")
