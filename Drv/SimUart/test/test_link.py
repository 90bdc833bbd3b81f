"""SerialLink timing and fault model, with bare endpoints (no framing)."""
import math
from fractions import Fraction

import pytest

from Fw.runtime import Runtime

from Drv.SimUart.link import LinkFaults, SerialLink


class End:
    """A minimal endpoint: records what arrives and when, and carrier changes."""

    def __init__(self, name):
        self.name = name
        self.tx = None
        self.got: list[tuple[int, bytes]] = []
        self.carrier: list[bool] = []

    def link_attached(self, tx, link):
        self.tx = tx
        self.runtime = link.runtime

    def wire_in(self, data):
        self.got.append((self.runtime.now_us, bytes(data)))

    def carrier_changed(self, up):
        self.carrier.append(up)


def make(rate=10_000, **kw):
    runtime = Runtime()
    a, b = End("a"), End("b")
    link = SerialLink(runtime, rate, **kw)
    link.attach(a, b)
    return runtime, link, a, b


def send_back_to_back(end, frames):
    """Sends frames one after another, each as soon as the previous left the line."""
    queue = list(frames)

    def next_frame():
        if queue:
            end.tx.transmit(queue.pop(0), next_frame)
    next_frame()


def test_byte_time_at_10_and_40_kbps():
    for rate, byte_us in ((10_000, 100), (40_000, 25)):
        runtime, link, a, b = make(rate)
        assert link.byte_time_us == byte_us
        assert a.tx.transmit(b"x" * 10, lambda: None) == 10 * byte_us
        runtime.run_for(10_000_000)
        assert b.got == [(10 * byte_us, b"x" * 10)]


def test_from_baud_counts_start_and_stop_bits():
    link = SerialLink.from_baud(Runtime(), 100_000)             # 8N1: 10 bits a character
    assert link.rate_bytes_per_s == 10_000
    link = SerialLink.from_baud(Runtime(), 115_200, parity=True, stop_bits=2)
    assert link.byte_time_us == Fraction(12 * 1_000_000, 115_200)


def test_write_later_than_line_free_starts_at_write_time():
    runtime, link, a, b = make()
    runtime.run_for(5_000)
    a.tx.transmit(b"abc", lambda: None)
    runtime.run_for(1_000_000)
    assert b.got == [(5_300, b"abc")]


def test_back_to_back_frames_do_not_drift_at_an_awkward_rate():
    # 3,000 characters/s: 333.33 µs a byte. Rounding per frame would lose up to 1 µs each.
    runtime, link, a, b = make(3_000)
    send_back_to_back(a, [b"y" * 7] * 300)
    runtime.run_for(10_000_000)
    assert len(b.got) == 300
    for k, (t, _) in enumerate(b.got, start=1):
        assert t == math.ceil(Fraction(7 * k * 1_000_000, 3_000))


def test_one_frame_at_a_time_on_a_wire():
    runtime, link, a, b = make()
    a.tx.transmit(b"1", lambda: None)
    with pytest.raises(RuntimeError):
        a.tx.transmit(b"2", lambda: None)


def test_full_duplex_directions_are_independent():
    runtime, link, a, b = make()
    send_back_to_back(a, [b"A" * 100] * 5)
    send_back_to_back(b, [b"B" * 100] * 5)
    runtime.run_for(1_000_000)
    expected = [10_000 * k for k in range(1, 6)]
    assert [t for t, _ in b.got] == expected
    assert [t for t, _ in a.got] == expected
    assert all(d == b"A" * 100 for _, d in b.got) and all(d == b"B" * 100 for _, d in a.got)


def test_cut_loses_exactly_the_bytes_on_the_line_and_restore_ends_it():
    runtime, link, a, b = make()
    a.tx.transmit(bytes(range(100)), lambda: None)          # bytes i on [100 i, 100 i + 100)
    runtime.after(2_050, link.cut)                           # during byte 20
    runtime.after(5_000, link.restore)                       # byte 50 starts at 5000: kept
    runtime.run_for(1_000_000)
    assert b.got == [(10_000, bytes(range(20)) + bytes(range(50, 100)))]
    assert link.stats(a).bytes_cut == 30
    assert a.carrier == b.carrier == [False, True]
    assert not link.is_cut


def test_bytes_sent_while_cut_are_lost_and_sender_is_not_blocked():
    runtime, link, a, b = make(carrier_detect=False)
    link.cut()
    done = []
    a.tx.transmit(b"lost", lambda: done.append(runtime.now_us))
    runtime.run_for(1_000_000)
    assert b.got == [] and done == [400]                     # clocked out at line rate anyway
    assert a.carrier == b.carrier == []                      # no carrier detect: silent
    link.restore()
    a.tx.transmit(b"back", lambda: None)
    runtime.run_for(1_000_000)
    assert [d for _, d in b.got] == [b"back"]


def test_bit_errors_are_deterministic_and_at_the_requested_rate():
    def run(seed):
        runtime, link, a, b = make(faults=LinkFaults(bit_error_rate=1e-3), seed=seed)
        send_back_to_back(a, [bytes(1000)] * 100)
        runtime.run_for(100_000_000)
        return b"".join(d for _, d in b.got), link.stats(a)

    data, stats = run(7)
    flipped = sum(bin(x).count("1") for x in data)          # all-zero payload: ones are flips
    assert flipped == stats.bits_flipped
    # 800,000 bits at 1e-3: mean 800, sd ~28; five sigma either way.
    assert 660 < flipped < 940
    assert run(7)[0] == data                                 # same seed, same damage
    assert run(8)[0] != data


def test_fault_rates_can_be_set_per_direction():
    runtime, link, a, b = make()
    link.set_bit_error_rate(0.5, sender=a)
    send_back_to_back(a, [bytes(100)] * 10)
    send_back_to_back(b, [bytes(100)] * 10)
    runtime.run_for(10_000_000)
    assert b"".join(d for _, d in a.got) == bytes(1000)      # b -> a untouched
    assert link.stats(a).bits_flipped > 0 and link.stats(b).bits_flipped == 0


def test_drop_rate_removes_bytes():
    runtime, link, a, b = make(faults=LinkFaults(drop_rate=0.01), seed=3)
    send_back_to_back(a, [bytes(range(256)) * 4] * 50)
    runtime.run_for(100_000_000)
    received = sum(len(d) for _, d in b.got)
    stats = link.stats(a)
    assert received + stats.bytes_dropped == 51_200
    assert 300 < stats.bytes_dropped < 730                  # mean 512, sd ~22


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan")])
def test_bad_fault_rates_refused(bad):
    link = SerialLink(Runtime())
    with pytest.raises(ValueError):
        link.set_bit_error_rate(bad)
    with pytest.raises(ValueError):
        link.set_drop_rate(bad)


def test_bad_rate_and_wiring_refused():
    with pytest.raises(ValueError):
        SerialLink(Runtime(), 0)
    link = SerialLink(Runtime())
    a = End("a")
    with pytest.raises(ValueError):
        link.attach(a, a)
    with pytest.raises(ValueError):
        link.wire_from(End("stranger"))
