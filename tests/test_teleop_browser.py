"""The demonstration tool in a real browser: ``make teleop``'s page, driven by headless Chromium.

A person's whole (short) episode through the served page: key presses for depth and yaw,
clicks on the pad, the episode ending at its step limit and saving itself; then the saved
file must hold exactly the actions those clicks and keys mean.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from paper_repro.config import ConfigError
from paper_repro.demos import browser, server, views
from paper_repro.demos import dataset as ds

PAD = views.PAD_SIZE
PAD_PIXEL_M = 2 * views.MAX_SUBGOAL / PAD  # one pad pixel in metres: how exact a click can be
# The episode: (steps of the drive, the HL action each pad click / Space must have recorded).
DRIVE = [("key", "w"), ("key", "a"), ("click", (120, 30)),  # forward 1.425 m, up 0.5 m, yaw left
         ("key", "ArrowDown"), ("click", (200, 150)),  # back-right, down 0.5 m
         ("key", "d"), ("key", "d"), ("key", " ")]  # turn right alone (Space)


def expected_actions(drive, depth_step=0.5, yaw_step=math.pi / 8) -> np.ndarray:
    """What each step should record, worked out from the drive alone (not by the tool's code)."""
    actions, dz, dpsi = [], 0.0, 0.0
    for kind, value in drive:
        if kind == "key" and value in ("w", "ArrowUp", "s", "ArrowDown"):
            dz += depth_step if value in ("w", "ArrowUp") else -depth_step
        elif kind == "key" and value in ("a", "ArrowLeft", "d", "ArrowRight"):
            dpsi += yaw_step if value in ("a", "ArrowLeft") else -yaw_step
        else:
            x, y = value if kind == "click" else (PAD / 2, PAD / 2)
            actions.append([*views.pad_to_action(x, y, PAD, PAD), dz, dpsi])
            dz = dpsi = 0.0
    return np.array(actions, dtype=np.float32)


def test_expected_actions_follow_the_pad_convention():
    np.testing.assert_allclose(expected_actions(DRIVE), [[1.425, 0.0, 0.5, math.pi / 8],
                                                         [-0.475, -1.2667, -0.5, 0.0],
                                                         [0.0, 0.0, 0.0, -math.pi / 4]], atol=1e-3)


def test_options_are_checked_before_serving(tmp_path):
    with pytest.raises(ConfigError, match="port"):
        server.TeleopOptions(port=80)
    with pytest.raises(ConfigError, match="noise"):
        server.TeleopOptions(noise="loud")
    with pytest.raises(ConfigError, match="fog_density"):
        server.TeleopOptions(fog_density=-1.0)
    expert = tmp_path / "expert"
    expert.mkdir()
    (expert / "recording.json").write_text("{}")
    with pytest.raises(ConfigError, match="expert's recording"):
        server.check_dataset_folder(expert)
    (tmp_path / "file.npz").write_bytes(b"")
    with pytest.raises(ConfigError, match="folder"):
        server.check_dataset_folder(tmp_path / "file.npz")
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        with pytest.raises(ConfigError, match="in use"):
            server.check_port_free(busy.getsockname()[1])


def test_the_served_app_saves_each_episode_once_as_it_ends(tmp_path, monkeypatch):
    options = server.TeleopOptions(controller="pd", max_steps=2, out=str(tmp_path / "human"), noise="none")
    monkeypatch.setenv(server.OPTIONS_ENV_VAR, server.server_environment(options)[server.OPTIONS_ENV_VAR])
    app = server.app_from_environment()  # what the app notebook runs in its kernel
    assert app.session.env.config.max_episode_steps == 2 and app.session.dataset_path == tmp_path / "human"
    goal = app.session.goal_in_body()
    bearing = round(math.degrees(math.atan2(goal[1], goal[0])))
    assert f"bearing {bearing:+d} deg" in app.status.value  # the cue's numbers, as text
    app._on_event({"type": "click", "dataX": 120, "dataY": 0})
    assert app.session.saved is None and not list(tmp_path.glob("human/*.npz"))
    app._on_event({"type": "keydown", "key": " "})  # the second step ends the episode: saved
    (file,) = ds.episode_files(tmp_path / "human")
    assert f"saved {file}" in app.message.value
    with pytest.raises(RuntimeError, match="already saved"):
        app.session.save()
    app._new_episode()
    assert app.session.saved is None and app.session.length == 0


@pytest.mark.skipif(browser.missing() is not None, reason=f"no headless Chromium: {browser.missing()}")
def test_a_person_records_a_demo_through_the_served_page(tmp_path):
    out = tmp_path / "human"
    options = server.TeleopOptions(port=server.free_port(), controller="pd", max_steps=3, out=str(out))
    with browser.open_tool(options, log=tmp_path / "voila.log") as page:
        assert page.step_count() == 0 and "running" in page.text("status")
        page.drive(DRIVE)
        saved = page.wait_saved()
        assert "done: time_limit" in page.text("status")
        shot = page.screenshot(tmp_path / "screens" / "demo_tool_browser.png")
    assert shot.read_bytes()[:4] == b"\x89PNG" and shot.stat().st_size > 10_000
    (episode,) = ds.load_dataset(out)
    assert str(ds.episode_files(out)[0]) == saved
    expected = expected_actions(DRIVE)
    assert episode.length == len(expected) == options.max_steps
    np.testing.assert_allclose(episode.actions[:, :2], expected[:, :2], atol=PAD_PIXEL_M + 1e-6)  # clicks
    np.testing.assert_allclose(episode.actions[:, 2:], expected[:, 2:], atol=1e-6)  # keys
    meta = episode.metadata
    assert meta["source"] == "human" and meta["reason"] == "time_limit" and meta["ll_controller"] == "pd"
    assert episode.truncated.tolist() == [False, False, True]
