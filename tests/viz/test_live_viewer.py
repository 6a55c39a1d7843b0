"""The live viewer's server: loopback only, and gone when ``armrl play`` is stopped."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SCENARIOS, run_cli

LISTEN = "0A"  # TCP state in /proc/net/tcp


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("live") / "run"
    proc = run_cli(
        "run", SCENARIOS / "paper_case1.toml", "--duration", "1", "--no-figures", "--no-html",
        "--out", out,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return out


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _listening(pid: int) -> list[str]:
    """The local addresses (hex, as /proc/net/tcp{,6} write them) ``pid`` listens on."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with_target = os.readlink(fd) if fd.is_symlink() else ""
        if with_target.startswith("socket:["):
            inodes.add(with_target[8:-1])
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == LISTEN and fields[9] in inodes:
                found.append(fields[1].split(":")[0])
    return found


LOOPBACK = {"0100007F", "00000000000000000000000001000000"}  # 127.0.0.1, ::1


def test_play_listens_on_loopback_only_and_sigterm_leaves_no_process(run_dir):
    proc = subprocess.Popen(
        [sys.executable, "-m", "armrl.commands.cli", "play", str(run_dir), "--loop"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert "live viewer: http://127.0.0.1:" in line, (line, proc.stderr.read())
        servers = _children(proc.pid)
        assert servers, "no server process"
        addresses = [a for pid in [proc.pid, *servers] for a in _listening(pid)]
        assert len(addresses) >= 2, addresses  # the web server and the ZeroMQ socket
        assert set(addresses) <= LOOPBACK, addresses
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 128 + signal.SIGTERM
        deadline = time.monotonic() + 10
        while any(Path(f"/proc/{pid}").exists() for pid in servers):
            assert time.monotonic() < deadline, f"server {servers} still runs"
            time.sleep(0.1)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_play_without_loop_says_it_plays_once(run_dir):
    proc = run_cli("play", run_dir, "--speed", "50")
    assert proc.returncode == 0, proc.stderr
    assert "plays the run once" in proc.stdout and "Ctrl-C" not in proc.stdout, proc.stdout
