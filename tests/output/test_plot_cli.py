"""bin/appel plot / emulate / ports as a user runs them: a round trip through the emulator, and bad inputs
(missing port, busy port, silent plotter, drawing larger than the paper, unknown device) that end in one line
on stderr, exit 2, and a journal that stays."""

import os
import subprocess

import pytest
import serial

from AppelWorkbench.output.hpgl import drawing_to_hpgl
from AppelWorkbench.output.devices import load_device

from plotkit import APPEL, EmulatorProcess, fast_device


def run(*args, timeout=120):
    p = subprocess.run(APPEL + [str(a) for a in args], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture
def hpgl_file(tmp_path, small_drawing):
    path = tmp_path / "job.hpgl"
    path.write_text(drawing_to_hpgl(small_drawing, load_device("hp7475a")).text)
    return path


def one_line_error(code, err, words):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("appel: error: ") and words in lines[0], err


def test_emulate_and_plot_from_the_command_line(hpgl_file, tmp_path):
    svg = tmp_path / "drawn.svg"
    png = tmp_path / "drawn.png"
    emu = subprocess.Popen(APPEL + ["emulate", "--speed", "4000", "--lift", "0", "--exit-idle", "1.5", "--svg", str(svg),
                                    "--png", str(png)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = emu.stdout.readline().strip().split(" on ")[-1]
        code, out, err = run("plot", hpgl_file, "--port", port, "--baud", 230400, "--no-progress")
        assert code == 0, err
        assert "plotted" in out and not os.path.exists(str(hpgl_file) + ".journal")
        assert emu.wait(60) == 0
        assert "<path" in svg.read_text()
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    finally:
        if emu.poll() is None:
            emu.kill()


def test_ctrl_c_lifts_the_pen_stops_and_resume_finishes(hpgl_file, small_drawing):
    import signal
    import time
    from plotkit import compare_strokes
    emu = EmulatorProcess("query", fast_device(), speed=300.0)      # slow pen: the plot takes seconds
    journal = str(hpgl_file) + ".journal"
    try:
        port = emu.start()
        p = subprocess.Popen(APPEL + ["plot", str(hpgl_file), "--port", port, "--baud", "230400", "--no-progress"],
                             stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        t_end = time.monotonic() + 60
        while emu.state()["bytes"] < 1000 and time.monotonic() < t_end:   # plotting has begun
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        assert p.returncode == 2 and "stopped by the user" in err and "paused with the pen up" in err, err
        assert os.path.exists(journal)
        assert emu.wait_idle(30) and not emu.state()["pen_down"]
        code, _, err = run("plot", hpgl_file, "--port", port, "--baud", 230400, "--no-progress", "--resume")
        assert code == 0, err
        assert emu.wait_idle(60)
        missing, foreign, _ = compare_strokes(small_drawing, load_device("hp7475a"), emu.state()["segments"])
        assert not missing and not foreign and not os.path.exists(journal)
    finally:
        emu.stop()


def test_ports_lists_without_error():
    code, out, err = run("ports")
    assert code == 0 and err == ""


def test_a_port_that_does_not_exist(hpgl_file):
    code, _, err = run("plot", hpgl_file, "--port", "/dev/ttyUSB_nonexistent")
    one_line_error(code, err, "serial port /dev/ttyUSB_nonexistent does not exist")
    assert not os.path.exists(str(hpgl_file) + ".journal")      # nothing started: no journal to trip over


def test_a_busy_port(hpgl_file):
    emu = EmulatorProcess("query", fast_device())
    try:
        port = emu.start()
        with serial.Serial(port, 9600, exclusive=True):
            code, _, err = run("plot", hpgl_file, "--port", port)
        one_line_error(code, err, "is busy")
    finally:
        emu.stop()


def test_a_plotter_that_never_answers_times_out_and_keeps_the_journal(hpgl_file):
    emu = EmulatorProcess("query", fast_device(), answers=False)
    journal = str(hpgl_file) + ".journal"
    try:
        port = emu.start()
        code, _, err = run("plot", hpgl_file, "--port", port, "--timeout", "1", "--no-progress")
        one_line_error(code, err, "did not answer")
        assert os.path.exists(journal)
        # Nothing was drawn: a plain plot may start over. Once something is confirmed it refuses to.
        code, _, err = run("plot", hpgl_file, "--port", port, "--timeout", "1", "--no-progress")
        one_line_error(code, err, "did not answer")
        with open(journal, "a") as fh:
            fh.write('{"confirmed": 5}\n')
        code, _, err = run("plot", hpgl_file, "--port", port)
        one_line_error(code, err, "--resume")
        code, _, err = run("plot", hpgl_file, "--port", port, "--device", "nosuchplotter", "--resume")
        one_line_error(code, err, "unknown device 'nosuchplotter'")
        assert os.path.exists(journal)
    finally:
        emu.stop()


def test_a_drawing_larger_than_the_paper(tmp_path):
    big = tmp_path / "big.hpgl"
    big.write_text("IN;\nSP1;\nPU0,0;\nPD16000,11000;\nPU;\nSP0;\n")
    code, _, err = run("plot", big, "--port", "/dev/null")
    one_line_error(code, err, "use a larger --paper")
    code, _, err = run("plot", big, "--port", "/dev/ttyUSB_nonexistent", "--paper", "A3")
    one_line_error(code, err, "does not exist")          # it fits A3: the next problem is the port


def test_an_unknown_device(hpgl_file):
    code, _, err = run("plot", hpgl_file, "--port", "/dev/null", "--device", "hp9999")
    one_line_error(code, err, "unknown device 'hp9999'; use one of")
