"""SIGTERM and Ctrl-C while the command line writes an output file: one line on stderr, the
exit code of the signal, and no temporary file left behind."""

import os
import signal
import subprocess
import sys

import pytest

from crowdwalk.sims.output import files

# Runs the command line with the writer of one output file slowed down once the file has
# content: it says "writing" on stdout, then sleeps, so that the signal lands mid-write.
SLOW_WRITE = """
import sys, time
import numpy as np
import crowdwalk.sims.output.recording as recording
from crowdwalk.sims.cli.main import main

def pause():
    print("writing", flush=True)
    time.sleep(120)

if sys.argv[1] == "trace":
    real = np.savez_compressed
    def slow(f, **arrays):
        real(f, **arrays)
        f.flush()
        pause()
    np.savez_compressed = slow
else:
    real = recording._write_reduced
    def slow(rec, *args):
        real(rec, *args)
        rec.flush()
        pause()
    recording._write_reduced = slow
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize(("sig", "code", "line"), [(signal.SIGTERM, 143, "terminated"),
                                                    (signal.SIGINT, 130, "interrupted")])
@pytest.mark.parametrize(("kind", "option", "name"), [("trace", "--trace", "t.npz"),
                                                      ("recording", "--rerun", "r.rrd")])
def test_a_signal_during_a_write_leaves_no_temporary_file(tmp_path, sig, code, line, kind,
                                                          option, name) -> None:
    out = tmp_path / name
    proc = subprocess.Popen([sys.executable, "-c", SLOW_WRITE, kind, "episode", "--Z", "8",
                             "--duration", "3", option, str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline() == "writing\n"
        (tmp,) = tmp_path.iterdir()  # the temporary file, being written
        assert tmp.name.startswith(f".{name}.") and tmp.stat().st_size > 0
        proc.send_signal(sig)
        rest, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code
    assert err == f"crowdwalk: {line}\n" and rest == ""
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_removes_its_file_on_any_exception(tmp_path) -> None:
    target = tmp_path / "x.bin"
    with pytest.raises(KeyboardInterrupt), files.atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == [] and files._PENDING == set()
    with files.atomic_path(target) as tmp:
        tmp.write_bytes(b"whole")
    assert target.read_bytes() == b"whole" and list(tmp_path.iterdir()) == [target]
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def test_remove_pending_is_what_a_worker_runs_on_sigterm(tmp_path) -> None:
    with files.atomic_path(tmp_path / "y.rrd") as tmp:
        tmp.write_bytes(b"partial")
        files.remove_pending()
        assert not tmp.exists() and files._PENDING == set()
        tmp.write_bytes(b"again")  # the writer goes on: it is replaced as usual
    assert (tmp_path / "y.rrd").read_bytes() == b"again"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
