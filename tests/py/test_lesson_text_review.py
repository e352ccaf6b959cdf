"""Lesson text against its mechanics and its numbers (issue 33, item 5: an expert's read).

Each test reads the lesson source it guards: what the prose says about grading must be what the
cell metadata does, and every number the prose states is recomputed with the rlf kernels or read
from the module the prose describes.
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import io
import json
import re

import lesson_text
import numpy as np
import pytest
from lesson_text import cell_with, cells, flat

from rlf.envs import corridor, tabular_model
from rlf.judge.metadata import exercise_specs
from rlf.tabular import value_iteration


def _src(cell: dict) -> str:
    return "".join(cell["source"])


def _grade_id(cell: dict) -> str | None:
    return (cell["metadata"].get("nbgrader") or {}).get("grade_id")


def _specs(stem: str) -> dict:
    nb = lesson_text.load_lesson(lesson_text.ROOT / "lessons" / f"{stem}.md")
    return {s["id"]: s for _, s in exercise_specs(nb)}


# ── 12: section A is practice (instant, advisory), B–D are graded on submission ──────────
SECTION_A = {"s12-a1", "s12-a2", "s12-a3a", "s12-a3b", "s12-a3c", "s12-a4", "s12-a4b", "s12-a5"}


def test_12_model_answers_ship_only_for_practice_exercises() -> None:
    specs = _specs("12-exercises")
    assert {i for i in specs if i.startswith("s12-a")} == SECTION_A
    # the notebook carries model answers (explain) for these: they must be instant, so advisory
    tree = ast.parse(cell_with("12-exercises", "MODEL_ANSWERS = {"))
    (answers,) = [n.value for n in tree.body
                  if isinstance(n, ast.Assign) and n.targets[0].id == "MODEL_ANSWERS"]
    assert set(ast.literal_eval(answers)) <= SECTION_A
    for ex_id in SECTION_A:
        assert specs[ex_id].get("feedback") == "instant", f"{ex_id}: answer in the notebook, yet graded"
    # everything else a machine marks is judged on submission, with no key in the notebook
    for ex_id, spec in specs.items():
        if ex_id not in SECTION_A and spec["kind"] != "rubric":
            assert spec.get("feedback", "on-submit") == "on-submit", ex_id
    text = flat("12-exercises")
    assert "because nothing in this notebook knows" not in text
    assert "Section A is for practice, sections B to D are graded **on submission**" in text
    assert "the gradebook lists section A's points as *advisory*" in text
    assert "## Section A — conceptual questions (practice)" in text


def test_12_points_summary_prints_practice_apart_from_graded() -> None:
    from rlf.grading import formative
    from rlf.judge.assign import _exercises, key_source
    from rlf.judge.keys import build_key

    nb = lesson_text.load_lesson(lesson_text.ROOT / "lessons" / "12-exercises.md")
    specs = _specs("12-exercises")
    out = io.StringIO()
    saved = dict(formative._STATE["keys"])
    try:
        with contextlib.redirect_stdout(out):
            exec(key_source(build_key(_exercises(nb), "s12", mode="hashed")), {})  # noqa: S102
            exec(cell_with("12-exercises", "for ex_id in installed():"), {})  # noqa: S102
    finally:
        formative._STATE["keys"].clear()
        formative._STATE["keys"].update(saved)
    printed = out.getvalue()
    practice = sum(specs[i]["points"] for i in SECTION_A)
    graded = sum(s["points"] for i, s in specs.items() if i not in SECTION_A and s["kind"] != "rubric")
    assert practice == 11
    assert f"{practice:.0f} advisory practice points (section A), {graded:.0f} points graded on " \
           "submission" in printed
    assert re.search(r"s12-a1 +mcq +2 points, marked at once in this notebook: practice, advisory", printed)
    assert re.search(r"s12-b1 +\w+ +\d+ points, marked by the course grader on submission", printed)


# ── 09: graded questions, with their worked solutions after them ──────────────────────────
def _run_09_until(grade_id: str) -> tuple[str, str]:
    """Run lesson 09's code cells before the cell ``grade_id``; return (prose, printed output)."""
    prose, out = [], io.StringIO()
    ns: dict = {}
    for cell in cells("09-gate-corner"):
        if _grade_id(cell) == grade_id:
            break
        if cell["cell_type"] == "markdown":
            prose.append(_src(cell))
            continue
        with contextlib.redirect_stdout(out):
            exec(compile(_src(cell), f"09:{_grade_id(cell)}", "exec"), ns)  # noqa: S102
    else:
        raise AssertionError(f"no cell {grade_id}")
    return re.sub(r"\s+", " ", "\n".join(prose)), out.getvalue()


def test_09_no_graded_answer_is_worked_out_before_its_question() -> None:
    specs = _specs("09-gate-corner")
    for ex_id, spec in specs.items():  # graded as an exam is: nothing ships, nothing is instant
        assert spec.get("feedback", "on-submit") == "on-submit", ex_id
    v3 = value_iteration(tabular_model(corridor(3)), 0.9).v[0]
    assert v3 == pytest.approx(6.2)
    assert specs["s9-a2"]["options"][specs["s9-a2"]["answer"][0]].endswith("= 6.2")
    prose, printed = _run_09_until("s9-a2-show")
    assert "6.2" not in prose and "6.2" not in printed, "question 2's answer precedes the question"
    # and the worked solution does follow it
    prose_after, printed_after = _run_09_until("s9-b1")
    assert "$V^* = -1 - 0.9 + 0.9^2\\cdot 10 = 6.2$" in prose_after
    assert "V*(start) = 6.2000" in printed_after


def test_09_four_point_five_eight_is_a_convention_not_the_wrong_state() -> None:
    text = flat("09-gate-corner")
    assert "describes the wrong state" not in text
    # rewards on moves (the course's corridor): the chapter's expression is four moves out
    chapter_b = -1 + 0.9 * (-1 + 0.9 * (-1 + 0.9 * 10))
    v4 = value_iteration(tabular_model(corridor(4)), 0.9).v[0]
    assert v4 == pytest.approx(chapter_b) == pytest.approx(4.58)
    # rewards on states, goal state worth 10: the lesson's own backup gives it three moves out
    _, printed = _run_09_until("s9-b1")
    assert "rewards on states, 3 moves from the goal: V = 4.5800" in printed
    assert "the chapter's option B: 4.5800" in printed
    # R(s) + gamma R(s1) + gamma^2 R(s2) + gamma^3 V(goal), as the prose writes it
    m = re.search(r"\$(-1 - 0\.9 - 0\.81 \+ 0\.9\^3\\cdot 10) = 4\.58\$, exactly three moves away", text)
    assert m and lesson_text.arith(m.group(1)) == pytest.approx(chapter_b)
    assert "in which rewards belong to states" in text


def test_09_attributions_and_header_say_what_is_true() -> None:
    text = flat("09-gate-corner")
    assert "adapted from GATE CS 2020" not in text
    assert "### Question 1 (GATE-style)" in text
    assert "reinforcement learning is not on the GATE Computer Science syllabus" in text
    assert "past questions" not in text
    assert "checked automatically" not in text
    assert "graded when you submit the notebook" in text


# ── 06b: what the solving preset changes, listed truly; runs counted once ──────────────────
def _assignments(src: str) -> dict:
    """The plain top-level assignments (``a, b = 1, 2``) of a cell, as Python values."""
    out = {}
    for node in ast.parse(src).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
            single = isinstance(target, ast.Name)
            names = [target] if single else getattr(target, "elts", [])
            values = [value] if single else getattr(value, "elts", [])
            for name, v in zip(names, values):
                with contextlib.suppress(ValueError):
                    out[name.id] = ast.literal_eval(v)
    return out


def _table(text: str, header: str) -> dict[str, list[str]]:
    rows = {}
    for line in text[text.index(header):].splitlines()[2:]:
        if not line.startswith("|"):
            break
        row = [c.strip() for c in line.strip("|").split("|")]
        rows[row[0]] = row[1:]
    return rows


def _sci(v: float) -> str:
    mantissa, exponent = f"{v:.6e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def test_06b_lists_every_setting_the_solving_preset_changes() -> None:
    from rlf.agents.dqn import DQN_CARTPOLE as p
    from rlf.agents.dqn import DQNConfig

    src = cell_with("06b-dqn-cartpole", "def train_step(batch):")
    cell = _assignments(src)
    clip = float(re.search(r"clip_grad_norm\(optimizer\.grads, ([0-9.]+)\)", src).group(1))
    assert "huber_loss(q_sa, y)" in src and "next_q.max(axis=1)" in src
    layers = re.search(r"q_net = mlp\(\[obs_dim, ([0-9, ]+), n_actions\]", src).group(1)
    assert p.lr_end_fraction == pytest.approx(0.1)  # "tenfold"
    steps = lambda v: f"{v:,} steps"  # noqa: E731
    expected = {
        "TD target": ["one step, max of the target net",
                      f"{'Double DQN' if p.double else 'DQN'}, {p.n_step}-step returns"],
        "loss": [f"Huber, gradient norm clipped at {clip:g}",
                 f"{p.loss.upper()}, {'no clipping' if p.max_grad_norm is None else '?'}"],
        "learning rate": [f"{_sci(cell['learning_rate'])}, constant",
                          f"{_sci(p.learning_rate)}, decaying tenfold over "
                          f"{p.lr_anneal_steps // 1000}k steps"],
        "replay buffer": [f"{cell['buffer_size']:,} transitions", f"{p.buffer_size:,} transitions"],
        "mini-batch": [str(cell["batch_size"]), str(p.batch_size)],
        "gradient step": ["every step", f"every {p.train_every} steps"],
        "warm-up before learning": [steps(cell["learning_starts"]), steps(p.learning_starts)],
        "ε": [f"{cell['eps_start']:g} → {cell['eps_end']:g} over {steps(cell['eps_decay_steps'])}",
              f"{p.start_epsilon:g} → {p.end_epsilon:g} over {steps(p.exploration_steps)}"],
        "hidden layers": [layers, ", ".join(map(str, p.hidden))],
        "target copy": [f"every {cell['target_every']} steps", f"every {p.target_update_every} steps"],
    }
    text = lesson_text.text("06b-dqn-cartpole")
    assert _table(text, "| setting | the cell above | `DQN_CARTPOLE` |") == expected
    # every field the preset changes from the library defaults (the cell's settings, but for the
    # learning-rate schedule, which the cell leaves constant) has a row that shows the change
    row_of = {"double": "TD target", "n_step": "TD target", "loss": "loss", "max_grad_norm": "loss",
              "learning_rate": "learning rate", "lr_end_fraction": "learning rate",
              "lr_anneal_steps": "learning rate", "anneal_lr": "learning rate",
              "buffer_size": "replay buffer", "batch_size": "mini-batch",
              "train_every": "gradient step", "learning_starts": "warm-up before learning",
              "start_epsilon": "ε", "end_epsilon": "ε", "exploration_steps": "ε",
              "hidden": "hidden layers", "target_update_every": "target copy"}
    default = DQNConfig()
    changed = {f.name for f in dataclasses.fields(DQNConfig)
               if getattr(p, f.name) != getattr(default, f.name)} - {"total_steps"}
    assert changed <= set(row_of), changed - set(row_of)
    for name in changed:
        assert expected[row_of[name]][0] != expected[row_of[name]][1], name
    prose = flat("06b-dqn-cartpole")
    assert "is not a bigger net: Double DQN with 4-step returns" not in prose
    assert "We have not measured which of these matter most one at a time" in prose


def test_spread_phrases_count_distinct_runs() -> None:
    from training_claims import distinct_runs, spread_phrase

    spread = lesson_text.ROOT / "tests" / "fixtures" / "training-spread.jsonl"
    rows = [json.loads(line) for line in spread.read_text().splitlines() if line.strip()]
    assert len([r for r in rows if r["claim"] == "dqn-browser"]) == 30
    assert len(distinct_runs(rows, "dqn-browser")) == 20
    assert spread_phrase(rows, "dqn-browser").startswith("in 20 measured runs")
    assert "in 20 measured runs it needed" in flat("06b-dqn-cartpole")
    assert "in 30 measured runs it needed 84k" not in flat("06b-dqn-cartpole")


# ── 04d: the update is a semi-gradient step, in the text as in exercise B6 ────────────────
def test_04d_calls_the_network_update_a_semi_gradient_step() -> None:
    text = flat("04d-dqn")
    assert "is a gradient step on the squared TD error" not in text
    assert "That is a **semi-gradient** step on $\\delta^2$" in text
    # the claim: with the target built from the same theta, delta * dQ/dtheta is not minus the
    # gradient of delta^2 / 2 (a linear Q on one transition, gamma 0.9)
    rng = np.random.default_rng(0)
    phi_s, phi_s2, theta = rng.normal(size=(3, 3))
    r, gamma = 1.0, 0.9

    def half_square(th):
        return 0.5 * (r + gamma * phi_s2 @ th - phi_s @ th) ** 2

    delta = r + gamma * phi_s2 @ theta - phi_s @ theta
    h = 1e-6
    full = np.array([(half_square(theta + h * e) - half_square(theta - h * e)) / (2 * h)
                     for e in np.eye(3)])
    assert np.allclose(full, delta * (gamma * phi_s2 - phi_s), atol=1e-6)
    assert not np.allclose(full, -delta * phi_s, atol=1e-3)


# ── 11: how often to learn, stated as what the settings do ────────────────────────────────
def test_11_train_every_claims_are_what_the_settings_do() -> None:
    text = flat("11-lab-lander")
    assert "roughly a third of the time" not in text
    assert "learned no worse" not in text
    tree = ast.parse(cell_with("11-lab-lander", "SETTINGS = dict("))
    (call,) = [n.value for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "SETTINGS"]
    settings = {kw.arg: ast.literal_eval(kw.value) for kw in call.keywords
                if isinstance(kw.value, ast.Constant)}
    every, batch = settings["train_every"], settings["batch_size"]
    assert f"This page takes one every {every} steps (`train_every={every}`)" in text
    assert (f"replays {batch // every} sampled transitions per environment step (a batch of {batch} "
            f"every {every} steps)") in text
    assert {4: "a quarter"}[every] + " of the gradient steps" in text
    assert "is not something this course has measured on the lander" in text


# ── nits: 12 B3b, 07's corridor return, 04c's algorithm switch ────────────────────────────
def test_12_b3b_says_how_each_action_reaches_state_1() -> None:
    import gymnasium as gym

    lake = gym.make("FrozenLake-v1").unwrapped
    LEFT, DOWN, RIGHT, UP = range(4)
    into_1 = {a: sum(p for p, s2, _, _ in lake.P[0][a] if s2 == 1) for a in range(4)}
    assert into_1 == {LEFT: 0, DOWN: pytest.approx(1 / 3), RIGHT: pytest.approx(1 / 3),
                      UP: pytest.approx(1 / 3)}
    # RIGHT reaches 1 when it goes as pressed; DOWN and UP when they slip to the right (the
    # middle entry of P[s][a] is the intended move, the others the two at right angles)
    assert [s2 for _, s2, _, _ in lake.P[0][RIGHT]][1] == 1
    assert [s2 for _, s2, _, _ in lake.P[0][DOWN]] == [0, 4, 1]
    assert [s2 for _, s2, _, _ in lake.P[0][UP]] == [1, 0, 0]
    text = flat("12-exercises")
    assert "DOWN, RIGHT and UP can each slide RIGHT into state 1" not in text
    assert ("Every other action reaches state 1 one time in three: RIGHT when it goes the way it "
            "was pressed, DOWN and UP when they slip to the right") in text


def test_07_corridor_return_climbs_from_the_starting_policys_value() -> None:
    src = cell_with("07-visual-diagrams", "corridor_P = {")
    ns: dict = {"np": np}
    exec(compile(src[: src.index("grid = np.linspace")], "07:corridor", "exec"), ns)  # noqa: S102
    start = ns["value_of"](0.05)
    assert start == pytest.approx(-82.1, abs=0.01)
    assert "p(right) = 0.05, value {value_of(0.05):.2f}" in src  # "printed above"
    text = flat("07-visual-diagrams")
    assert "climbs from tens of steps" not in text
    assert (f"climbs from the starting policy's expected ${round(start)}$ ($p = 0.05$, printed "
            "above)") in text


def test_04c_algorithm_switch_keeps_seed_and_count_not_episodes() -> None:
    from rlf.viz.widgets import GridWorldCore

    core = GridWorldCore(seed=3)
    core.train(1000)
    q_returns, q_steps, q_table = list(core.returns), core.steps, core.q.copy()
    first_goal = q_returns.index(1.0)
    core.configure(algorithm="sarsa")
    assert core.episodes == 1000 and core.chunks == [1000] and core.seed == 3
    # the very same moves up to the first reward (every Q-value 0), different ones later
    a, b = GridWorldCore(seed=3), GridWorldCore(seed=3, algorithm="sarsa")
    a.train(first_goal + 1)
    b.train(first_goal + 1)
    assert a.steps == b.steps and np.array_equal(a.q, b.q)
    assert core.steps != q_steps and not np.allclose(core.q, q_table)
    text = flat("04c-q-learning")
    assert "see how the same episodes fill the table" not in text
    assert ("The widget retrains from the same seed for the same number of episodes. Until the goal "
            "is first reached every Q-value is 0 and both learners make the very same moves") in text
