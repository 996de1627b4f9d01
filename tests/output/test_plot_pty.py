"""The sender against the emulator on a real pty: every handshake with a 256-byte buffer draws exactly the
Drawing's segments without overflow; 20 line drops at random byte offsets, each followed by --resume, end with
every stroke drawn once or (bounded) twice and nothing foreign."""

import numpy as np
import pytest

from AppelWorkbench.output.hpgl import drawing_to_hpgl
from AppelWorkbench.output.hpgl_interp import PenState, split_commands, step
from AppelWorkbench.output.plotter import PlotterError, Sender, SendSettings

from plotkit import EmulatorProcess, compare_strokes, emulator, fast_device

BAUD = 230400


def settings(mode, **kw):
    return SendSettings(**{"handshake": mode, "baud": BAUD, "timeout_s": 5.0, **kw})


@pytest.mark.parametrize("mode", ["query", "xonxoff", "rtscts", "none"])
def test_round_trip_in_every_handshake_mode(mode, test_drawing, tmp_path):
    device = fast_device()
    text = drawing_to_hpgl(test_drawing, device).text
    emu = EmulatorProcess(mode, device)
    try:
        port = emu.start()
        journal = tmp_path / "job.journal"
        stats = Sender(text, device, port, settings(mode), str(journal)).run()
        assert emu.wait_idle(30)
        st = emu.state()
        assert st["error"] is None, st["error"]
        assert st["max_fill"] <= 256
        print(f"{mode}: fullest buffer {st['max_fill']}, most bytes after an XOFF {st['after_xoff']}")
        missing, foreign, dup = compare_strokes(test_drawing, device, st["segments"])
        assert not missing and not foreign and dup == 0
        assert not journal.exists()                  # a finished job leaves no journal
        assert stats["oa_queries"] > 10 and (mode != "query" or stats["esc_b_queries"] > 0)
    finally:
        emu.stop()


@pytest.mark.parametrize("mode,words", [("none", "OVERFLOW: byte"), ("xonxoff", "ignored XOFF")])
def test_the_emulator_fails_loudly_when_a_sender_overflows_it(mode, words, test_drawing):
    import time

    import serial
    device = fast_device()
    data = drawing_to_hpgl(test_drawing, device).text.encode()
    emu = emulator(mode, device)
    try:
        port = emu.start()
        with serial.Serial(port, BAUD, timeout=0) as ser:    # no flow control at all: cat file > port
            sent, heard_xoff, deadline = 0, False, time.monotonic() + 20
            # Write in small pieces; in xonxoff mode go on writing after the plotter's XOFF has arrived
            # (the sender heard it and ignored it), however the machine's load interleaves the two sides.
            while sent < len(data) and not emu.error and time.monotonic() < deadline:
                try:
                    sent += ser.write(data[sent:sent + 64])
                    heard_xoff = heard_xoff or b"\x13" in ser.read(4096)
                except serial.SerialException:              # the emulator dropped the line: it failed
                    break
                if mode == "xonxoff" and not heard_xoff:
                    time.sleep(0.001)                      # let the emulator read: it is the one to say stop
            assert mode != "xonxoff" or heard_xoff or emu.error
        for _ in range(500):
            if emu.error:
                break
            time.sleep(0.01)
        assert emu.error and words in emu.error
    finally:
        emu.stop()


def redraw_bound(text, window):
    """Most segments in any run of consecutive commands within `window` bytes: what one fault can redraw."""
    st, lens, segs = PenState(), [], []
    for c in split_commands(text):
        st, s = step(st, c)
        lens.append(len(c.encode()))
        segs.append(len(s))
    best, j, total, count = 0, 0, 0, 0
    for i in range(len(lens)):
        while j < len(lens) and total + lens[j] <= window:
            total += lens[j]
            count += segs[j]
            j += 1
        best = max(best, count)
        total -= lens[i]
        count -= segs[i]
    return best


def test_line_drops_at_20_random_offsets_then_resume(small_drawing, tmp_path):
    device = fast_device()
    text = drawing_to_hpgl(small_drawing, device).text
    rng = np.random.default_rng(1968)
    offsets = sorted(rng.integers(20, len(text) - 20, 20).tolist())
    bound = redraw_bound(text, 256 + 3)
    worst = 0
    for k, offset in enumerate(offsets):
        fault = ("cable", "power")[k % 2]
        emu = EmulatorProcess("query", device, drop_after=offset, fault=fault)
        journal = tmp_path / f"job{k}.journal"
        try:
            port = emu.start()
            with pytest.raises(PlotterError, match="lost the plotter .* --resume"):
                Sender(text, device, port, settings("query"), str(journal)).run()
            assert journal.exists()
            if k % 4 < 2:
                emu.wait_idle(10)        # the cable goes back in after the plotter ran dry; else at once
            port = emu.reconnect()
            stats = Sender(text, device, port, settings("query"), str(journal)).run(resume=True)
            assert emu.wait_idle(30)
            st = emu.state()
            assert st["error"] is None, st["error"]
            missing, foreign, dup = compare_strokes(small_drawing, device, st["segments"])
            assert not missing, f"offset {offset} ({fault}): {len(missing)} strokes lost"
            assert not foreign, f"offset {offset} ({fault}): foreign strokes {sorted(foreign)[:3]}"
            assert dup <= bound, f"offset {offset} ({fault}): {dup} strokes drawn twice > bound {bound}"
            assert stats["resumed_from"] > 0 or offset < 200
            worst = max(worst, dup)
            assert not journal.exists()
        finally:
            emu.stop()
    print(f"fault injection: 20 drops, worst {worst} strokes drawn twice (bound {bound})")


def test_a_byte_lost_to_line_noise_stops_the_job_at_the_next_position_answer_and_resume_completes_it(
        small_drawing, tmp_path):
    # A digit lost from a relative move puts every later stroke off by its error: the plotter's OA answer
    # then disagrees with the file, the sender discards the plotter's buffer, lifts the pen and stops; the
    # journal keeps the last answer that agreed, and --resume (absolute move first) draws the rest. In
    # xonxoff mode the bytes on the line are the same every run, so a clean run shows which byte is a digit.
    device = fast_device()
    text = drawing_to_hpgl(small_drawing, device).text
    emu = EmulatorProcess("xonxoff", device, record=True)
    try:
        Sender(text, device, emu.start(), settings("xonxoff"), str(tmp_path / "clean.journal")).run()
        assert emu.wait_idle(30)
        stream = emu.state()["received"]
    finally:
        emu.stop()
    # A digit followed by another digit inside a PD coordinate list, at a third and at two thirds of the stream.
    picks = []
    for frac in (1 / 3, 2 / 3):
        j = stream.index(b"PD", int(frac * len(stream))) + 2
        while not (chr(stream[j]).isdigit() and chr(stream[j + 1]).isdigit()):
            j += 1
        picks.append(j)
    for n, pos in enumerate(picks):
        emu = EmulatorProcess("xonxoff", device, lose_bytes=[pos + 1])
        journal = tmp_path / f"noisy{n}.journal"
        try:
            port = emu.start()
            with pytest.raises(PlotterError, match=r"reports its pen at .* lost or garbled .* --resume"):
                Sender(text, device, port, settings("xonxoff"), str(journal)).run()
            assert journal.exists()
            assert emu.wait_idle(10)
            stats = Sender(text, device, emu.reconnect(), settings("xonxoff"), str(journal)).run(resume=True)
            assert emu.wait_idle(30)
            st = emu.state()
            assert st["error"] is None, st["error"]
            missing, foreign, dup = compare_strokes(small_drawing, device, st["segments"])
            assert not missing, f"byte {pos + 1} lost: {len(missing)} strokes never drawn"
            # What ran astray before the answer came: at most the strokes of one confirmation window.
            assert len(foreign) <= redraw_bound(text, 2 * 256 + 3), f"byte {pos + 1} lost: {len(foreign)} foreign strokes"
            assert stats["resumed_from"] > 0 and not journal.exists()
        finally:
            emu.stop()


def test_the_bytes_on_the_line_are_what_the_summary_counts(small_drawing, tmp_path):
    # xonxoff: no ESC.B queries, so the plotter receives exactly ESC.K, ESC.L, the file and the OA queries.
    from AppelWorkbench.output.plotter import bytes_on_line
    device = fast_device()
    text = drawing_to_hpgl(small_drawing, device).text
    emu = EmulatorProcess("xonxoff", device)
    try:
        stats = Sender(text, device, emu.start(), settings("xonxoff"), str(tmp_path / "j")).run()
        assert emu.wait_idle(30)
        got = emu.state()["bytes"]
    finally:
        emu.stop()
    assert got == bytes_on_line(text, 256) == len(text.encode()) + 6 + 3 * stats["oa_queries"]
