"""``make teleop``: the demonstration tool served as a web page on localhost (Voila).

Voila runs the tiny app notebook ``teleop_app.ipynb`` beside this file in a fresh kernel per
browser tab and shows only its output: the :class:`~paper_repro.demos.teleop.TeleopApp`
widget. The options travel to that kernel as one JSON environment variable, and are checked
here *before* any server starts, so a bad port, fog, noise preset or dataset folder fails at
once with one line instead of as a traceback in a browser tab.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Iterator

from paper_repro import config as config_lib
from paper_repro.config import ConfigError

APP_NOTEBOOK = Path(__file__).with_name("teleop_app.ipynb")
OPTIONS_ENV_VAR = "PAPER_REPRO_TELEOP"
DEFAULT_PORT = 8866
FLAGS = {"port": "--port", "fog_density": "--fog", "noise": "--noise", "controller": "--controller",
         "max_steps": "--max-steps"}


@dataclasses.dataclass(frozen=True)
class TeleopOptions:
    """What ``make teleop`` serves: where, in which conditions, and where the demos go."""

    port: int = DEFAULT_PORT
    fog_density: float = 0.03  # the training conditions, like the expert's demos
    noise: str = "none"
    out: str | None = None  # dataset folder; None: data/demos/human_demos
    controller: str = "default"  # LL controller executing the subgoals
    max_steps: int | None = None  # HL steps per episode; None: the HL env's 100

    def __post_init__(self) -> None:
        config_lib.check_number(self, "port", low=1024, high=65535, integer=True)
        config_lib.check_conditions(self)
        if self.max_steps is not None:
            config_lib.check_number(self, "max_steps", low=1, high=10_000, integer=True)

    @property
    def dataset_path(self) -> Path:
        from paper_repro.demos import dataset as ds

        return Path(self.out) if self.out else ds.default_human_path()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/"


def check_port_free(port: int) -> None:
    """Refuse a port something already listens on (Voila would pick another one silently)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            raise ConfigError(f"port {port} is in use on 127.0.0.1: stop what runs there or pass "
                              "--port N (1024-65535)") from None


def free_port() -> int:
    """A port nothing listens on now (tests and benchmarks)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def check_dataset_folder(folder: Path) -> None:
    """The folder must be a human-demo dataset folder (or not exist yet), never a file or the
    expert's resumable recording, whose numbering human episodes would break."""
    from paper_repro.demos import dataset as ds
    from paper_repro.demos.recorder import RECORDING_FILE

    if folder.suffix == ".npz" or (folder.exists() and not folder.is_dir()):
        raise ConfigError(f"--out {folder}: a dataset is a folder of episode files; give a folder path")
    if (folder / RECORDING_FILE).exists():
        raise ConfigError(f"--out {folder} is the expert's recording (it holds {RECORDING_FILE}); human demos go "
                          f"in their own folder beside it (default {ds.default_human_path()})")
    parent = next((p for p in [folder, *folder.parents] if p.exists()), None)
    if parent is None or not os.access(parent, os.W_OK):
        raise ConfigError(f"--out {folder}: cannot create or write it ({parent} is not writable)")


def check(options: TeleopOptions) -> None:
    """Everything that can be known before serving: Voila installed, the port, the folder."""
    if not APP_NOTEBOOK.is_file():
        raise ConfigError(f"the app notebook {APP_NOTEBOOK} is missing: reinstall the kit (make setup)")
    try:
        import voila  # noqa: F401 - only whether it is installed
    except ImportError:
        raise ConfigError("voila is not installed: run `make setup` (the dev extra installs it)") from None
    check_port_free(options.port)
    check_dataset_folder(options.dataset_path)


def voila_command(options: TeleopOptions) -> list[str]:
    return [sys.executable, "-m", "voila", str(APP_NOTEBOOK), "--no-browser", f"--port={options.port}",
            "--Voila.ip=127.0.0.1", "--show_tracebacks=True", "--theme=light"]


def server_environment(options: TeleopOptions) -> dict[str, str]:
    """This process's environment (scale, root, MUJOCO_GL) plus the options for the kernel."""
    payload = {**dataclasses.asdict(options), "out": str(options.dataset_path)}
    return {**os.environ, OPTIONS_ENV_VAR: json.dumps(payload)}


def options_from_environment() -> TeleopOptions:
    """In the app's kernel: the options ``make teleop`` was started with (defaults without it)."""
    raw = os.environ.get(OPTIONS_ENV_VAR)
    return TeleopOptions(**json.loads(raw)) if raw else TeleopOptions()


def app_from_environment():
    """The app notebook's one call: a :class:`TeleopApp` in the served conditions, saving each
    episode as it ends."""
    from paper_repro.config import HighLevelEnvConfig
    from paper_repro.demos import recorder
    from paper_repro.demos.teleop import TeleopApp, TeleopSession

    options = options_from_environment()
    env_config = HighLevelEnvConfig()
    if options.max_steps is not None:
        env_config = dataclasses.replace(env_config, max_episode_steps=options.max_steps)
    env = recorder.make_env(options.controller, options.fog_density, options.noise, env_config)
    session = TeleopSession(env=env, noise=options.noise, dataset_path=options.dataset_path)
    return TeleopApp(session=session, autosave=True)


@contextlib.contextmanager
def running(options: TeleopOptions, timeout: float = 120.0, log: Path | None = None) -> Iterator[str]:
    """Serve in the background while the block runs; yields the page's URL. Stops the server and
    its kernels (one process group) on exit."""
    check(options)
    out = open(log, "wb") if log is not None else subprocess.DEVNULL
    process = subprocess.Popen(voila_command(options), env=server_environment(options), stdout=out,
                               stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _wait_until_serving(options.url, process, timeout, log)
        yield options.url
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        if log is not None:
            out.close()


def _wait_until_serving(url: str, process: subprocess.Popen, timeout: float, log: Path | None) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"voila exited with code {process.returncode} before serving {url}"
                               + (f"; its log: {log}" if log else ""))
        try:  # a static path: asking for the page itself would start a kernel
            with urllib.request.urlopen(url + "favicon.ico", timeout=2):
                return
        except urllib.error.HTTPError:
            return  # any HTTP answer (here a 404) means Voila is serving
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            time.sleep(0.3)
    raise RuntimeError(f"voila did not answer at {url} within {timeout:.0f} s" + (f"; its log: {log}" if log else ""))


def main(port: int = DEFAULT_PORT, fog: float = 0.03, noise: str = "none", out: str | None = None,
         controller: str = "default", max_steps: int | None = None) -> None:
    """``teleop`` command: check the options, then serve until Ctrl-C."""
    try:
        options = TeleopOptions(port=port, fog_density=fog, noise=noise, out=out, controller=controller,
                                max_steps=max_steps)
    except ConfigError as error:  # name the command-line flag, not the dataclass field
        text = str(error)
        for field, flag in FLAGS.items():
            text = text.replace(f"TeleopOptions.{field} = ", f"{flag} ")
        raise ConfigError(text) from None
    check(options)
    print(f"demonstration tool: open {options.url} in a browser (Ctrl-C stops it); each episode is saved "
          f"when it ends into {options.dataset_path}/ (source=human)", flush=True)
    process = subprocess.Popen(voila_command(options), env=server_environment(options))
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))  # a stopped `make teleop` stops Voila too
    try:
        process.wait()
    except KeyboardInterrupt:
        pass
    finally:
        if process.poll() is None:
            process.terminate()
            process.wait(timeout=15)

