"""Human teleoperation: the paper's demonstration tool, as a notebook widget.

The operator sees the live camera (centre), the sonar fan (top right) and a goal cue (bottom
right: a line from the vehicle toward the goal), and clicks the control pad: the click's
position becomes (dx, dy) of the HL action (``views.pad_to_action``: up = forward, left =
+dy). Depth and yaw are set with buttons or keys (W/S depth up/down, A/D yaw left/right,
also the arrow keys, while the mouse is over the pad) and go out with the next click;
a click at the pad's centre (or Space / the "send" button) sends depth and yaw alone.
Every action is one HL step, recorded into the same :class:`~paper_repro.demos.dataset.Episode`
format as the scripted expert's (``source="human"``), so the two kinds of demos mix.

The logic is :class:`TeleopSession` (no widgets: unit-tested by calling ``click`` / ``key``
directly); :class:`TeleopApp` only lays out ipywidgets around it (``make teleop`` serves it as a
web page with Voila: ``demos/server.py``; its widgets carry ``teleop-*`` CSS classes so a real
browser can drive it: ``demos/browser.py``). Click coordinates come
from ``ipyevents`` (ipywidgets' Image has no click position); without it, a 7x7 grid of
buttons stands in for the pad.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from paper_repro.demos import dataset as ds
from paper_repro.demos import views
from paper_repro.demos.recorder import EpisodeBuilder, controller_details, controller_name, make_env, \
    termination_reason

DEPTH_KEYS = {"w": +1, "ArrowUp": +1, "s": -1, "ArrowDown": -1}
YAW_KEYS = {"a": +1, "ArrowLeft": +1, "d": -1, "ArrowRight": -1}
SEND_KEYS = (" ", "Enter")
HUMAN_NAME = ds.HUMAN_NAME
default_human_path = ds.default_human_path


class TeleopSession:
    """One operator, one HL env: turns clicks and keys into HL steps and records the episode."""

    def __init__(self, env=None, controller: Any = "default", fog_density: float = 0.03, noise: str = "none",
                 depth_step: float = 0.5, yaw_step: float = math.pi / 8, pad_size: int = views.PAD_SIZE,
                 dataset_path: str | Path | None = None):
        self.env = env if env is not None else make_env(controller, fog_density, noise)
        cam = self.env.config.sim.camera
        self.fog_density = float(cam.fog_density)
        self.noise = noise if isinstance(noise, str) else "custom"
        self.depth_step, self.yaw_step = float(depth_step), float(yaw_step)
        self.pad_size = int(pad_size)
        self.max_subgoal = float(self.env.config.max_subgoal)
        self.dataset_path = Path(dataset_path) if dataset_path is not None else default_human_path()
        self.builder = EpisodeBuilder()
        self.saved: Path | None = None  # the file this episode went to, once saved
        self.pending_dz = 0.0
        self.pending_dpsi = 0.0
        self.last_action: np.ndarray | None = None
        self.observation: dict[str, np.ndarray] | None = None
        self.info: dict[str, Any] | None = None
        self.seed: int | None = None
        self.goal_area: str | None = None
        self._episodes_started = 0

    # ------------------------------------------------------------------ episode

    def new_episode(self, goal_area: str | None = None, goal: np.ndarray | None = None,
                    seed: int | None = None) -> dict[str, Any]:
        """Reset the env to a goal area (sampled goal) or an exact ``goal`` [x, y, z]."""
        self.seed = int(seed) if seed is not None else self._episodes_started
        self._episodes_started += 1
        options: dict[str, Any] = {}
        if goal is not None:
            options["goal"] = np.asarray(goal, dtype=np.float64)[:3]
        elif goal_area is not None:
            options["goal_area"] = goal_area
        self.observation, self.info = self.env.reset(seed=self.seed, options=options)
        self.goal_area = self.info.get("goal_area") or goal_area
        self.builder.start(self.observation, self.info)
        self.saved = None
        self.pending_dz = self.pending_dpsi = 0.0
        self.last_action = None
        return self.info

    @property
    def done(self) -> bool:
        return self.builder.done

    @property
    def length(self) -> int:
        return self.builder.length

    def _require_running(self) -> None:
        if not self.builder.started:
            raise RuntimeError("no episode is running: call new_episode() first")
        if self.done:
            raise RuntimeError("the episode has ended (reached the goal, collided or timed out): save it or "
                               "start a new episode")

    def step(self, action: np.ndarray):
        """Send one HL action; record the transition. Returns the env's step tuple."""
        self._require_running()
        action = np.asarray(action, dtype=np.float32).reshape(-1)
        if action.shape != (4,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action {action.tolist()} must be 4 finite numbers [dx, dy, dz, dpsi]")
        bound = np.array([self.max_subgoal] * 3 + [math.pi], dtype=np.float32)
        action = np.clip(action, -bound, bound)
        result = self.env.step(action)
        self.observation, reward, terminated, truncated, self.info = result
        self.builder.add(action, self.observation, reward, terminated, truncated, self.info)
        self.last_action = action
        return result

    # ------------------------------------------------------------------ operator inputs

    def pad_action(self, x: float, y: float) -> np.ndarray:
        """The HL action a click at pad pixel ``(x, y)`` sends: (dx, dy) from the click, pending dz, dpsi."""
        dx, dy = views.pad_to_action(x, y, self.pad_size, self.pad_size, self.max_subgoal)
        return np.array([dx, dy, self.pending_dz, self.pending_dpsi], dtype=np.float32)

    def click(self, x: float, y: float):
        """A click on the pad: one HL step; the pending depth / yaw go with it and are cleared."""
        action = self.pad_action(x, y)
        result = self.step(action)
        self.pending_dz = self.pending_dpsi = 0.0
        return result

    def adjust_depth(self, direction: int) -> float:
        """Raise (+1) or lower (-1) the pending depth change by ``depth_step``; returns it."""
        self.pending_dz = float(np.clip(self.pending_dz + np.sign(direction) * self.depth_step,
                                        -self.max_subgoal, self.max_subgoal))
        return self.pending_dz

    def adjust_yaw(self, direction: int) -> float:
        """Turn the pending yaw change left (+1) or right (-1) by ``yaw_step``; returns it."""
        self.pending_dpsi = float(np.clip(self.pending_dpsi + np.sign(direction) * self.yaw_step, -math.pi, math.pi))
        return self.pending_dpsi

    def send_pending(self):
        """Send the pending depth / yaw alone (a click at the pad's centre)."""
        return self.click(self.pad_size / 2.0, self.pad_size / 2.0)

    def key(self, key: str) -> bool:
        """Handle a key name (browser ``KeyboardEvent.key``); True if it meant something."""
        if key in DEPTH_KEYS or key.lower() in DEPTH_KEYS:
            self.adjust_depth(DEPTH_KEYS.get(key, DEPTH_KEYS.get(key.lower())))
            return True
        if key in YAW_KEYS or key.lower() in YAW_KEYS:
            self.adjust_yaw(YAW_KEYS.get(key, YAW_KEYS.get(key.lower())))
            return True
        if key in SEND_KEYS:
            self.send_pending()
            return True
        return False

    # ------------------------------------------------------------------ recording

    def episode(self) -> ds.Episode:
        """The episode so far as a dataset :class:`Episode` (``source="human"``)."""
        if not self.builder.started:
            raise RuntimeError("no episode to save: call new_episode() and act first")
        info = self.info or {}
        metadata = ds.make_metadata(
            scenario=self.env.scenario.name, goal_area=self.goal_area, goal=self.env.goal_pose_world.tolist(), seed=self.seed,
            source="human", fog_density=self.fog_density, noise=self.noise, success=bool(info.get("is_success")),
            ll_controller=controller_name(self.env.controller),
            subgoal_reference=self.env.config.subgoal_reference,
            ll_controller_details=controller_details(self.env.controller),
            goal_kind="area" if self.goal_area else "point",
            reason=termination_reason(info, bool(self.builder.truncated and self.builder.truncated[-1])),
            final_distance=float(info.get("distance", float("nan"))),
        )
        return self.builder.build(metadata)

    def save(self, path: str | Path | None = None) -> Path:
        """Append the episode to the dataset folder (default ``data/demos/human_demos``); returns the file."""
        if self.length == 0:
            raise RuntimeError("the episode has no steps yet: nothing to save")
        if self.saved is not None:
            raise RuntimeError(f"this episode is already saved ({self.saved}): start a new episode")
        self.saved = ds.append_episode(Path(path) if path is not None else self.dataset_path, self.episode())
        return self.saved

    # ------------------------------------------------------------------ pictures

    def goal_in_body(self) -> np.ndarray:
        if self.observation is None:
            return np.zeros(3)
        return np.asarray(self.observation["state"][9:12], dtype=np.float64)

    def pictures(self) -> dict[str, np.ndarray]:
        """The tool's images (BGR): ``camera``, ``sonar``, ``cue``, ``pad``."""
        if self.observation is None:
            raise RuntimeError("no observation yet: call new_episode() first")
        return {
            "camera": views.camera_view(self.observation["camera"]),
            "sonar": views.sonar_fan(self.observation["sonar"]),
            "cue": views.draw_goal_cue(self.goal_in_body()),
            "pad": views.draw_pad(self.pad_size, self.last_action, (self.pending_dz, self.pending_dpsi),
                                  self.max_subgoal),
        }

    def view(self) -> np.ndarray:
        """The whole tool as one picture (the demo-acquisition figure)."""
        if self.observation is None:
            raise RuntimeError("no observation yet: call new_episode() first")
        return views.tool_view(self.observation["camera"], self.observation["sonar"], self.goal_in_body(),
                               self.last_action, (self.pending_dz, self.pending_dpsi))

    def status(self) -> str:
        """One line: the goal's distance, bearing and depth (what the cue draws, as text), the step,
        and how the episode ended (with what it collided)."""
        info = self.info or {}
        state = "done: " + termination_reason(info, bool(self.builder.truncated and self.builder.truncated[-1])) \
            if self.done else "running"
        if self.done and info.get("collision") and info.get("collision_with"):
            state += f" with {info['collision_with']}"
        gx, gy, gz = self.goal_in_body()
        return (f"goal area {self.goal_area or '-'} | step {self.length} | distance {info.get('distance', 0):.1f} m"
                f" | bearing {round(math.degrees(math.atan2(gy, gx))) + 0:+d} deg (+ left)"
                f" | {abs(gz):.1f} m {'above' if gz > 0 else 'below'}"
                f" | {state}")


class TeleopApp:
    """The ipywidgets UI around a :class:`TeleopSession`. ``display(app)`` or ``app.ui`` shows it."""

    def __init__(self, session: TeleopSession | None = None, goal_areas: tuple[str, ...] | None = None,
                 autosave: bool = False, **kwargs):
        import ipywidgets as w

        self.session = session or TeleopSession(**kwargs)
        self.autosave = autosave  # save each episode the moment it ends (the served page does)
        areas = goal_areas or tuple(self.session.env.config.goal_areas)
        self.camera = w.Image(format="png")
        self.sonar = w.Image(format="png")
        self.cue = w.Image(format="png")
        self.pad = w.Image(format="png", layout=w.Layout(width=f"{self.session.pad_size}px",
                                                          height=f"{self.session.pad_size}px"))
        self.area = w.Dropdown(options=list(areas), value=areas[0], description="goal area")
        self.message = w.HTML()  # errors and "saved ..." notes
        self.status = w.HTML()  # goal area, step, distance
        button = lambda text, handler: self._button(w, text, handler)  # noqa: E731
        controls = w.VBox([
            w.HBox([button("depth up (W)", lambda: self.session.adjust_depth(+1)),
                    button("depth down (S)", lambda: self.session.adjust_depth(-1))]),
            w.HBox([button("yaw left (A)", lambda: self.session.adjust_yaw(+1)),
                    button("yaw right (D)", lambda: self.session.adjust_yaw(-1))]),
            self._button(w, "send depth / yaw (Space)", self.session.send_pending, width="300px"),
            w.HBox([self.area, button("new episode", self._new_episode)]),
            w.HBox([button("save episode", self._save), button("discard", self._new_episode)]),
        ])
        pad_widget = self._pad_widget(w)
        self.ui = w.VBox([
            w.HBox([w.VBox([w.HTML("<b>control pad</b> (click: move)"), pad_widget, controls]),
                    w.VBox([w.HTML("<b>camera</b>"), self.camera]),
                    w.VBox([w.HTML("<b>sonar</b>"), self.sonar, w.HTML("<b>goal</b>"), self.cue])]),
            self.status,
            self.message,
        ])
        for name in ("camera", "sonar", "cue", "pad", "area", "message", "status"):
            getattr(self, name).add_class(f"teleop-{name}")  # stable handles for a browser (tests, bench)
        if self.session.observation is None:
            self.session.new_episode(goal_area=self.area.value)
        self.refresh()

    def _pad_widget(self, w):
        try:
            from ipyevents import Event
        except ImportError:  # no click coordinates: a grid of buttons stands in for the pad
            return self._button_grid(w)
        self.events = Event(source=self.pad, watched_events=["click", "keydown"], prevent_default_action=True)
        self.events.on_dom_event(self._on_event)
        return self.pad

    def _button_grid(self, w, n: int = 7):
        size = self.session.pad_size
        rows = []
        for i in range(n):
            row = []
            for j in range(n):
                x, y = (j + 0.5) * size / n, (i + 0.5) * size / n
                row.append(self._button(w, "+" if (i, j) == (n // 2, n // 2) else "",
                                        lambda x=x, y=y: self.session.click(x, y), width="32px"))
            rows.append(w.HBox(row))
        return w.VBox([self.pad, w.VBox(rows)])

    def _button(self, w, text: str, handler, width: str | None = None):
        button = w.Button(description=text, layout=w.Layout(width=width) if width else w.Layout())
        slug = "-".join(re.findall(r"[a-z]+", text.split(" (")[0].lower()))
        if slug:  # "save episode" -> class "teleop-save-episode", for a browser to find
            button.add_class(f"teleop-{slug}")
        button.on_click(lambda _: self._run(handler))
        return button

    def _run(self, handler) -> None:
        self.message.value = ""
        try:
            handler()
            if self.autosave and self.session.done and self.session.saved is None:
                self._save()
                self.message.value += " (the episode ended: pick a goal area and press new episode)"
            self.refresh()
        except RuntimeError as error:  # an ended episode, no episode: tell the operator
            self.message.value = f"<span style='color:#c33'>{error}</span>"

    def _on_event(self, event: dict) -> None:
        if event.get("type") == "click":
            if "dataX" in event:  # image pixel coordinates (ipyevents, Image source)
                x, y = float(event["dataX"]), float(event["dataY"])
            else:
                scale_x = self.session.pad_size / max(float(event.get("boundingRectWidth", 1.0)), 1.0)
                scale_y = self.session.pad_size / max(float(event.get("boundingRectHeight", 1.0)), 1.0)
                x, y = float(event["relativeX"]) * scale_x, float(event["relativeY"]) * scale_y
            self._run(lambda: self.session.click(x, y))
        elif event.get("type") == "keydown":
            self._run(lambda: self.session.key(str(event.get("key", ""))))

    def _new_episode(self) -> None:
        self.session.new_episode(goal_area=self.area.value)

    def _save(self) -> None:
        file = self.session.save()
        self.message.value = f"saved {file}"

    def refresh(self) -> None:
        pictures = self.session.pictures()
        self.camera.value = views.png_bytes(pictures["camera"])
        self.sonar.value = views.png_bytes(pictures["sonar"])
        self.cue.value = views.png_bytes(pictures["cue"])
        self.pad.value = views.png_bytes(pictures["pad"])
        self.status.value = self.session.status()

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.ui)
