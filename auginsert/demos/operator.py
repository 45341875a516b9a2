"""A person at the authors' keyboard, headless: the ``keyboard`` demo source.

The paper's demos came from a person at robosuite's keyboard (the authors' code): translation keys of the
peg arm in world axes, each a full-speed 3 mm step per control step while held, watching an
overhead and a front view at 640 px, no force display. :class:`KeyboardOperator` acts like one:

* **Keys of a keyboard, not a controller.** Each axis is -1, 0 or +1 per step: robosuite's keyboard
  device sums the key events of a step, and one event is already a full 3 mm step. A key press sends
  one event; a held key sends nothing more until the system's repeat delay has passed, then one
  event per step (the repeat rate, 25-33 Hz, is above the loop's), and only the key pressed last
  repeats. The person moves by *submovements*: plans a motion (error seen / 3 mm x a per-person
  gain: > 1 overshoots, < 1 undershoots), taps it out when it is a few steps, holds the key through
  the repeat delay when it is longer, lets go, and watches for the reaction delay and a little more
  before the next decision. A person who presses two lateral keys gets one event of the first
  (the second's press takes the repeat); many people move one axis at a time
  (``one_axis_probability``). Errors inside the dead band look aligned (hysteresis: while pushing,
  only an error past the dead band + ``realign_mm`` stops the push). The first key comes after the
  reaction delay.
* **What the views show, not the simulator's truth.** The estimate is the true peg-hole offset
  (world frame, peg centre minus hole centre) *delayed by the reaction time*, plus a per-demo bias
  and per-step noise, both in pixels of the view that shows the axis at its distance (the overhead
  view: world x and the insertion axis y, 0.91 mm/px; the front view: world z, 1.30 mm/px;
  ``constants.view_pixel_m``). We use this calibrated error model of the true pose rather than
  estimating from rendered 640 px views: rendering two such views per step on a CPU would cost
  more than the simulation, and the error model states its assumptions as numbers. The reading
  noise is correlated over ``noise_corr_s`` (a misread edge stays misread while the scene is
  still), so a still peg seldom looks as if it moved. No wrench, no velocity, no look-ahead enter.
* **Contact as a person meets it from the views.** Looks aligned, or the peg looks partly in the
  hole (it drops into the mouth under the pre-load as it passes over): hold the insertion key (in
  bursts, looking again after each). The peg does not go in (seen insertion under
  ``progress_mm`` over ``stall_steps`` once the key repeats and the delay has passed): let go and
  tap sideways, in turn around the estimate, then push again. Every push against the face winds
  the target in 3 mm per step (about 12 N a step here), so slow reactions end attempts at the force
  limit, as they would the person's: those attempts are discarded (the collection's acceptance rate
  counts them). A person who fails tries the same demo again (``auginsert.demos.collect``: the
  person is drawn once per demo), and a demo ends once success has held for 5 steps, as the
  authors' collection loop ended it.
* **Pauses** (no key) at a per-demo rate; traits differ per demo (:class:`OperatorTraits`).

Every trait is a field of :class:`OperatorParams` (the distribution) with its value and why;
:meth:`OperatorTraits.sample` draws one demo's person from a seeded generator, and the episode
records it.
"""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from auginsert.env import constants as const
from auginsert.env.objects import BODY_LENGTH_M, PEG_LENGTH_M

CONTACT_DISTANCE_M = BODY_LENGTH_M + PEG_LENGTH_M  # peg-hole centre distance with the tip on the face
INSERT_AXIS = 1  # world y
LATERAL_AXES = (0, 2)  # world x, z
# the view whose pixels measure each world axis (the overhead view shows x and y, the front view z and y)
AXIS_VIEWS = ("overhead", "overhead", "frontview")
SEARCH_TAPS = ((0, 1.0), (2, 1.0), (0, -1.0), (2, -1.0))  # (axis, sign) of the taps a stuck person tries in turn


@dataclasses.dataclass(frozen=True)
class OperatorParams:
    """Where one demo's person is drawn from (pairs are uniform ranges, inclusive for steps).

    Attributes:
        delay_steps: reaction delay, control steps; people react in 0.2-0.3 s, 4-6 steps at 20 Hz.
        bias_px: std of the per-demo misjudgement of each offset, pixels of its view (a person
            reads an edge against an edge to about a pixel, and misreads it the same way all demo).
        noise_px: std of the per-step reading noise, pixels (the issue's "of the order of a pixel").
        noise_corr_s: correlation time of the reading noise, s (an AR(1) process): a person's misreading
            of an edge holds while the scene is still, for about a glance (0.25 s); white noise made a
            still peg look moving on a third of the steps.
        loop_hz: steps of the collection loop per wall-clock second. The authors' loop ran as fast as
            the sim and its two 640 px views did; we assume real time, the control rate (20 Hz).
        repeat_delay_s: the system's key-repeat delay (GNOME's and Windows' default 0.5 s; X's 0.66 s).
        max_taps: planned motions of up to this many steps are tapped out, longer ones held (a
            person taps when the repeat delay would cost more than the taps), drawn per demo.
        tap_interval_steps: steps between taps (a person taps at 5-10 Hz).
        aligned_mm: lateral error that looks aligned (the dead band); below the 4.75 mm clearance,
            above a couple of pixels: some people are content sooner than others.
        realign_mm: while pushing, how far past the dead band the error must look before the
            person lets go of the push and corrects (hysteresis).
        gain: planned motion steps per 3 mm of seen error; < 1 undershoots, > 1 overshoots (the arm
            lags its target by ~0.5 s, so even 1 coasts past).
        hold_jitter_steps: std of a planned motion's length, steps.
        max_hold_steps: most motion steps planned before looking again (~0.4 s of repeat).
        watch_extra_steps: steps a person watches after a movement beyond the delay.
        still_mm_per_step: seen lateral speed under which the peg looks still; after a movement a
            person waits for it (the arm coasts ~10 steps after a key is let go) ...
        max_watch_steps: ... but no longer than this.
        one_axis_probability: share of demos whose person moves one lateral axis at a time (the
            larger error first); the others press both lateral keys when both are off.
        entered_mm: seen depth at which the peg looks partly in the hole (about 3 px): the person
            pushes then, centred or not (the pre-load drops the peg into the mouth as it passes
            over; from there lateral keys only press it against the wall), and does not stop the
            push to re-align.
        push_burst_steps: repeating steps the insertion key is held before letting go to look.
        progress_mm: insertion seen over the stall window that counts as "it is going in"
            (about two pixels: one pixel of noise on two readings is not progress).
        stall_steps: seen steps without progress, after the delay, before the push stops.
        pause_probability: per-decision chance of a pause, drawn per demo.
        pause_steps: length of a pause.
    """

    delay_steps: tuple[int, int] = (4, 6)
    bias_px: float = 1.0
    noise_px: float = 1.0
    noise_corr_s: float = 0.25
    loop_hz: float = 20.0
    repeat_delay_s: float = 0.5
    max_taps: tuple[int, int] = (1, 3)
    tap_interval_steps: tuple[int, int] = (2, 4)
    aligned_mm: tuple[float, float] = (1.5, 3.0)
    realign_mm: float = 1.5
    gain: tuple[float, float] = (0.7, 1.3)
    hold_jitter_steps: float = 0.7
    max_hold_steps: int = 8
    watch_extra_steps: tuple[int, int] = (0, 3)
    still_mm_per_step: float = 1.0
    max_watch_steps: int = 20
    one_axis_probability: float = 0.6
    entered_mm: float = 3.0
    push_burst_steps: tuple[int, int] = (6, 14)
    progress_mm: float = 1.5
    stall_steps: tuple[int, int] = (1, 3)
    pause_probability: tuple[float, float] = (0.0, 0.08)
    pause_steps: tuple[int, int] = (3, 10)


@dataclasses.dataclass(frozen=True)
class OperatorTraits:
    """One demo's person (drawn by :meth:`sample`; JSON-ready, recorded with the episode).

    Attributes:
        delay_steps, aligned_mm, gain, watch_steps, one_axis, push_burst_steps, stall_steps,
        pause_probability, max_taps, tap_interval_steps: drawn from :class:`OperatorParams`' ranges
        (``watch_steps`` = delay + extra).
        bias_m: (3,) misjudgement of the world offset, m. noise_m: (3,) per-step noise std, m.
        noise_rho: the reading noise's step-to-step correlation, exp(-1 / (noise_corr_s * loop_hz)) (0: white).
        repeat_delay_steps: steps from a key's press to its first repeat, repeat_delay_s * loop_hz.
        realign_mm, hold_jitter_steps, max_hold_steps, still_mm_per_step, max_watch_steps,
        entered_mm, progress_mm, pause_steps: as in :class:`OperatorParams`.
    """

    delay_steps: int
    bias_m: tuple[float, float, float]
    noise_m: tuple[float, float, float]
    noise_rho: float
    repeat_delay_steps: int
    max_taps: int
    tap_interval_steps: int
    aligned_mm: float
    realign_mm: float
    gain: float
    hold_jitter_steps: float
    max_hold_steps: int
    watch_steps: int
    still_mm_per_step: float
    max_watch_steps: int
    one_axis: bool
    entered_mm: float
    push_burst_steps: int
    progress_mm: float
    stall_steps: int
    pause_probability: float
    pause_steps: tuple[int, int]

    @classmethod
    def sample(cls, params: OperatorParams, rng: np.random.Generator) -> OperatorTraits:
        """One person from ``params``, drawn from ``rng``."""
        px = np.array([const.view_pixel_m(view) for view in AXIS_VIEWS])
        delay = int(rng.integers(params.delay_steps[0], params.delay_steps[1] + 1))
        return cls(
            delay_steps=delay,
            bias_m=tuple((rng.normal(0.0, params.bias_px, 3) * px).tolist()),
            noise_m=tuple((params.noise_px * px).tolist()),
            noise_rho=float(np.exp(-1.0 / (params.noise_corr_s * params.loop_hz))) if params.noise_corr_s > 0 else 0.0,
            repeat_delay_steps=round(params.repeat_delay_s * params.loop_hz),
            max_taps=int(rng.integers(params.max_taps[0], params.max_taps[1] + 1)),
            tap_interval_steps=int(rng.integers(params.tap_interval_steps[0], params.tap_interval_steps[1] + 1)),
            aligned_mm=float(rng.uniform(*params.aligned_mm)),
            realign_mm=params.realign_mm,
            gain=float(rng.uniform(*params.gain)),
            hold_jitter_steps=params.hold_jitter_steps,
            max_hold_steps=params.max_hold_steps,
            watch_steps=delay + int(rng.integers(params.watch_extra_steps[0], params.watch_extra_steps[1] + 1)),
            still_mm_per_step=params.still_mm_per_step,
            max_watch_steps=params.max_watch_steps,
            one_axis=bool(rng.random() < params.one_axis_probability),
            entered_mm=params.entered_mm,
            push_burst_steps=int(rng.integers(params.push_burst_steps[0], params.push_burst_steps[1] + 1)),
            progress_mm=params.progress_mm,
            stall_steps=int(rng.integers(params.stall_steps[0], params.stall_steps[1] + 1)),
            pause_probability=float(rng.uniform(*params.pause_probability)),
            pause_steps=tuple(params.pause_steps),
        )


class KeyboardOperator:
    """Keys in {-1, 0, +1} per world axis from delayed, biased, noisy views; one per episode.

    ``act(peg_in_hole, hole_rot, ft)`` has the scripted demonstrator's signature (``ft`` is
    ignored: the person sees no force display). ``mode`` is ``align``, ``push`` or ``search``;
    ``log`` counts the decisions (holds, taps, pushes, searches, pauses, re-aligns, stalls).

    Args:
        traits: the person.
        rng: this episode's generator (reading noise, hold jitter, search order, pauses).
    """

    def __init__(self, traits: OperatorTraits, rng: np.random.Generator) -> None:
        self.traits, self.rng = traits, rng
        self.mode = "align"
        self.log: collections.Counter = collections.Counter()
        self._truth: list[np.ndarray] = []  # the true world offset before each step (the views' scene)
        self._seen: list[np.ndarray] = []
        self._noise = rng.normal(0.0, 1.0, 3) * np.asarray(traits.noise_m)  # stationary from the start
        self._plan: collections.deque[np.ndarray] = collections.deque()
        self._keys(np.zeros(3), traits.delay_steps)  # the first key comes once the person has reacted
        self._push_start = 0
        self._watched = 0
        self._search_dir = int(rng.integers(4))

    # -------------------------------------------------------------- perception
    def _look(self) -> np.ndarray:
        """The offset as the person sees it now: the scene ``delay`` steps ago, biased and noisy."""
        t = self.traits
        scene = self._truth[max(0, len(self._truth) - 1 - t.delay_steps)]
        if len(self._seen):  # AR(1) reading noise of std noise_m
            fresh = self.rng.normal(0.0, 1.0, 3) * np.asarray(t.noise_m)
            self._noise = t.noise_rho * self._noise + np.sqrt(1.0 - t.noise_rho**2) * fresh
        return scene + np.asarray(t.bias_m) + self._noise

    def act(self, peg_in_hole: np.ndarray, hole_rot: np.ndarray, ft: np.ndarray | None = None) -> np.ndarray:
        """(3,) key action in {-1, 0, 1} (world x, y, z) for the next control step."""
        self._truth.append(np.asarray(hole_rot, dtype=float) @ np.asarray(peg_in_hole, dtype=float))
        self._seen.append(self._look())
        if not self._plan:
            self._decide()
        return self._plan.popleft() if self._plan else self._push_step()

    # -------------------------------------------------------------- decisions
    def _decide(self) -> None:
        t, seen = self.traits, self._seen[-1]
        if self.mode == "push":
            return  # the push is decided step by step (_push_step)
        if self.rng.random() < t.pause_probability:
            self.log["pauses"] += 1
            self._keys(np.zeros(3), int(self.rng.integers(t.pause_steps[0], t.pause_steps[1] + 1)))
            return
        if self._moving() and self._watched < t.max_watch_steps:
            self._watched += 1
            self._keys(np.zeros(3), 1)
            return
        self._watched = 0
        if self.mode == "search":
            self._search()
        elif (off := self._off_axes(seen, t.aligned_mm)) and not self._entered(seen):
            self._submovement(seen, off)
        else:
            self.log["pushes"] += 1
            self.mode, self._push_start = "push", len(self._seen)

    def _entered(self, seen: np.ndarray) -> bool:
        """The peg looks partly in the hole."""
        return (CONTACT_DISTANCE_M - abs(seen[INSERT_AXIS])) * 1000 > self.traits.entered_mm

    def _moving(self) -> bool:
        """The peg looks as if it still moves sideways (seen over the last two steps)."""
        if len(self._seen) < 3:
            return False
        speed = np.abs(self._seen[-1] - self._seen[-3])[list(LATERAL_AXES)].max() / 2
        return speed * 1000 > self.traits.still_mm_per_step

    def _off_axes(self, seen: np.ndarray, dead_band_mm: float) -> list[int]:
        """Lateral axes whose seen error is outside ``dead_band_mm``, the larger first."""
        axes = [a for a in LATERAL_AXES if abs(seen[a]) * 1000 > dead_band_mm]
        return sorted(axes, key=lambda a: -abs(seen[a]))

    def key_events(self, motion_steps: int) -> list[float]:
        """The steps of one key on which it sends an event (1.0), for ``motion_steps`` of motion.

        Up to ``max_taps`` steps are tapped, ``tap_interval_steps`` apart; more are held: the press's
        event, nothing until the repeat delay has passed, then one event per step.
        """
        t = self.traits
        if motion_steps <= t.max_taps:
            gap = [0.0] * (t.tap_interval_steps - 1)
            return ([1.0] + gap) * (motion_steps - 1) + [1.0]
        return [1.0] + [0.0] * (t.repeat_delay_steps - 1) + [1.0] * (motion_steps - 1)

    def _submovement(self, seen: np.ndarray, axes: list[int]) -> None:
        """Tap or hold the key(s) against the seen error for a planned motion, then watch.

        With two keys, the first (the larger error) sends its press's event and the second, pressed
        a step later, takes the repeat: only the key pressed last repeats.
        """
        t = self.traits
        axes = axes[:1] if t.one_axis else axes
        events = {}
        for i, a in enumerate(axes):
            planned = t.gain * abs(seen[a]) / const.ACTION_SCALE_M + self.rng.normal(0.0, t.hold_jitter_steps)
            steps = int(np.clip(round(planned), 1, t.max_hold_steps))
            self.log["taps" if steps <= t.max_taps else "holds"] += 1
            events[a] = self.key_events(steps) if i == len(axes) - 1 else [1.0]
        first = axes[0]
        schedule = {a: [0.0] * (a != first) + e for a, e in events.items()}  # the second key a step later
        for step in range(max(len(e) for e in schedule.values())):
            key = np.zeros(3)
            for a, e in schedule.items():
                key[a] = -np.sign(seen[a]) * e[step] if step < len(e) else 0.0
            self._plan.append(key)
        self._keys(np.zeros(3), t.watch_steps)

    def _push_step(self) -> np.ndarray:
        """One step of the push mode: hold the insertion key unless the views say stop.

        The held key sends its press's event, then repeats once the repeat delay has passed; the
        person expects progress only from then, after the reaction delay.
        """
        t, seen = self.traits, self._seen[-1]
        held = len(self._seen) - self._push_start
        if not self._entered(seen) and self._off_axes(seen, t.aligned_mm + t.realign_mm):
            self.log["realigns"] += 1
            self.mode = "align"
            self._keys(np.zeros(3), 1)
            return self._plan.popleft()
        repeating = held - t.repeat_delay_steps  # steps since the key began to repeat
        if repeating > t.delay_steps + t.stall_steps:
            window = t.stall_steps + 1
            gone_in = abs(self._seen[-1 - window][INSERT_AXIS]) - abs(seen[INSERT_AXIS])
            if gone_in * 1000 < t.progress_mm:
                self.log["stalls"] += 1
                self.mode = "search"
                self._keys(np.zeros(3), t.watch_steps)
                return self._plan.popleft()
        if repeating >= t.push_burst_steps:  # let go and look again, then push on
            self._keys(np.zeros(3), t.watch_steps)
            self._push_start = len(self._seen) + t.watch_steps
            return self._plan.popleft()
        key = np.zeros(3)
        key[INSERT_AXIS] = 1.0 if held == 0 or repeating >= 0 else 0.0
        return key

    def _search(self) -> None:
        """Aligned but stuck: a lateral tap in turn around the estimate, then push again.

        (A back-off along the insertion axis after some taps, once a branch here, never reached a
        kept demo: docs/measurements/touch/operator.md.)
        """
        t = self.traits
        self.log["searches"] += 1
        axis, sign = SEARCH_TAPS[self._search_dir % len(SEARCH_TAPS)]
        self._search_dir += 1
        tap = np.zeros(3)
        tap[axis] = sign
        self._keys(tap, 1)
        self._keys(np.zeros(3), t.watch_steps)
        self.mode, self._push_start = "push", len(self._seen) + 1 + t.watch_steps

    def _keys(self, key: np.ndarray, steps: int) -> None:
        self._plan.extend(np.array(key, dtype=float) for _ in range(steps))
