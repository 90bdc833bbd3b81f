"""The Rce deployment in process, its ground link fed damaged frames over a loopback socket.

Corrupted CRCs, truncated frames and garbage between frames are reported and
dropped; the next good command still completes (read back from the downlink).
"""
import select
import socket
import threading
import time

import pytest

from Drv.TcpClient.TcpClient import RECV_SIZE, TcpClient
from Fw.packets import apid, build_command, constant
from Fw.runtime import Runtime
from Fw.settings import load_settings
from Fw.topology import Deployment
from Utils.Framing import FprimeDeframer, TcFramer, TmDeframer, frame
from Utils.Framing.links import CCSDS, FPRIME


class Link:
    """The ground end of the link: a loopback server the deployment's TcpClient connects to."""

    def __init__(self, framing):
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(1)
        self.port = self.server.getsockname()[1]
        settings = load_settings().with_overrides(gds={"framing": framing, "port": self.port})
        self.runtime = Runtime()
        self.deployment = Deployment("Rce", self.runtime, settings=settings,
                                     options={"ground_link": True})
        self.deployment.start()
        self.conn, _ = self.server.accept()
        self.conn.setblocking(False)
        scid = int(constant("ComCfg.SpacecraftId"))
        self.down = TmDeframer(scid=scid) if framing == CCSDS else FprimeDeframer()
        self.tc = TcFramer(scid=scid)
        self.framing = framing
        self.events = []
        events = {}
        for name, comp in self.deployment.instances.items():
            for e in comp.SPEC.events.values():
                events[comp.base_id + e.id] = f"{name}.{e.name}"
        self.event_names = events

    def frame(self, packet):
        return self.tc.frame(packet) if self.framing == CCSDS else frame(packet)

    def pump(self, until, wall_timeout=5.0):
        deadline = time.monotonic() + wall_timeout
        while time.monotonic() < deadline:
            self.runtime.run_for(5_000)
            try:
                data = self.conn.recv(65536)
            except BlockingIOError:
                data = b""
            for packet in self.down.feed(data):
                if packet[:2] == b"\x00\x02":
                    self.events.append(self.event_names[int.from_bytes(packet[2:6], "big")])
            if until():
                return True
            time.sleep(0.001)
        return False

    def close(self):
        self.deployment.stop()
        self.conn.close()
        self.server.close()


@pytest.fixture(params=[CCSDS, FPRIME])
def link(request):
    link = Link(request.param)
    yield link
    link.close()


def no_op(link):
    return build_command(link.deployment["cmdDisp"].opcode("CMD_NO_OP"), b"")


def completes(link, count):
    return lambda: link.events.count("cmdDisp.OpCodeCompleted") >= count


def test_good_command_round_trip(link):
    link.conn.sendall(link.frame(no_op(link)))
    assert link.pump(completes(link, 1))


def test_corrupted_crc_then_good_command(link):
    bad = bytearray(link.frame(no_op(link)))
    bad[-2] ^= 0x5A
    link.conn.sendall(bytes(bad) + link.frame(no_op(link)))
    assert link.pump(lambda: completes(link, 1)() and "deframer.FrameDropped" in link.events)
    assert link.events.count("cmdDisp.OpCodeCompleted") == 1


def test_truncated_frame_then_good_command(link):
    link.conn.sendall(link.frame(no_op(link))[:-5] + link.frame(no_op(link)))
    assert link.pump(completes(link, 1))


def test_garbage_and_keepalives_between_frames(link):
    stream = b"sitting well" + b"\xde\xad\x00garbage" + link.frame(no_op(link)) + \
        b"sitting well" + link.frame(no_op(link))
    link.conn.sendall(stream)
    assert link.pump(completes(link, 2))


# ------------------------------------------------------------------ bursts and reconnection
class DrainedDownlink:
    """The ground's end read by a thread of its own, as the GDS reads: a large burst's
    downlink (its events) then never fills the socket while the test thread runs the
    scheduler. `recv` hands out what the thread has read."""

    def __init__(self, sock):
        self.sock = sock
        self._data = bytearray()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        while not self._stop.is_set():
            if select.select([self.sock], [], [], 0.05)[0]:
                try:
                    data = self.sock.recv(65536)
                except (BlockingIOError, OSError):
                    continue
                with self._lock:
                    self._data += data

    def recv(self, size):
        with self._lock:
            data = bytes(self._data[:size])
            del self._data[:size]
        if not data:
            raise BlockingIOError
        return data

    def close(self):
        self._stop.set()
        self._thread.join(2)
        self.sock.close()


def send_all(sock, data):
    """sendall on the test's non-blocking socket, from a thread: waits while TCP pushes back."""
    view = memoryview(data)
    while view:
        try:
            view = view[sock.send(view):]
        except BlockingIOError:
            select.select([], [sock], [], 0.1)


def test_a_burst_larger_than_the_dispatcher_queue_loses_no_command(link):
    """200 NO_OPs in one TCP write (the dispatcher's queue holds 64): each one completes; the
    link's reader waited inside its port call for room, and the queue kept its bound."""
    burst = b"".join(link.frame(no_op(link)) for _ in range(200))
    link.conn.sendall(burst)
    assert link.pump(completes(link, 200), wall_timeout=20)
    assert "cmdDisp.TooManyCommands" not in link.events
    queue = link.deployment["cmdDisp"].queue
    assert link.runtime.faults == [] and queue.waiting == 0
    assert queue.blocked_puts > 0 and queue.high_water <= queue.depth


@pytest.mark.parametrize("link", [FPRIME], indirect=True)
def test_a_burst_waits_in_tcp_instead_of_piling_up_in_the_flight_side(link):
    """Back-pressure reaches the reader: while the dispatcher's queue is full the reader's
    thread waits inside its port call and does not read, so most of a large burst is still in
    the socket, not in flight-side memory: at most one read's worth of commands was ever read
    from TCP and not yet in the dispatcher's queue."""
    count = 1200   # more than one 16 KiB read holds
    burst = b"".join(link.frame(no_op(link)) for _ in range(count))
    size = len(link.frame(no_op(link)))
    tcp = next(c for c in link.deployment.instances.values() if isinstance(c, TcpClient))
    queue = link.deployment["cmdDisp"].queue
    put, queued, ahead = queue.put, [0], []

    def noting(priority, message, queue_full, port="?"):
        done = put(priority, message, queue_full, port)
        if port == "seqCmdBuff":
            queued[0] += 1
            ahead.append(tcp.bytes_received // size - queued[0])
        return done
    queue.put = noting
    sock = link.conn
    link.conn = DrainedDownlink(sock)
    sender = threading.Thread(target=send_all, args=(sock, burst))
    sender.start()
    link.pump(completes(link, count), wall_timeout=60)
    sender.join(5)
    assert link.events.count("cmdDisp.OpCodeCompleted") == count
    assert queued[0] == count and queue.high_water <= queue.depth
    assert 0 < max(ahead) <= RECV_SIZE // size + 1


@pytest.mark.parametrize("link", [FPRIME], indirect=True)
def test_commands_to_a_busy_component_each_get_an_answer(link):
    """A burst of commands whose component answers later: past the dispatcher's table of 30
    outstanding commands each is refused with TooManyCommands, none is silently lost."""
    prm = build_command(link.deployment["prmDb"].opcode("PRM_SAVE_FILE"), b"")
    # The ground's source port is tracked (its status goes to the router, as in F Prime's Ref):
    # every command's answer reaches it.
    answers = []
    link.deployment.tap("cmdDisp", "seqCmdStatus", 0, lambda *args: answers.append(args))
    link.conn.sendall(b"".join(link.frame(prm) for _ in range(100)))
    assert link.pump(lambda: len(answers) >= 100, wall_timeout=60)
    assert {response for _, _, response in answers} <= {"OK", "EXECUTION_ERROR"}
    # What the ground sees: an answer event for each, or a count of the events the event
    # manager's full queue dropped (F Prime drops them too, and counts them).
    link.pump(lambda: False, wall_timeout=0.5)
    seen = sum(link.events.count(f"cmdDisp.{e}")
               for e in ("OpCodeCompleted", "OpCodeError", "TooManyCommands"))
    assert seen + link.deployment["eventManager"].events_dropped >= 100


def reconnect(link):
    """The ground drops the connection; the deployment's client connects again."""
    link.conn.close()
    link.server.settimeout(5)
    link.conn, _ = link.server.accept()
    link.conn.setblocking(False)


def long_frame(link):
    """A frame that claims many bytes (a file packet of 900): cut early, it would wait for
    them and swallow whatever the next connection sends first."""
    return link.frame(apid("FW_PACKET_FILE").to_bytes(2, "big") + bytes(range(256)) * 3
                      + bytes(132))


def test_a_frame_cut_by_a_reconnection_does_not_swallow_the_next_commands(link):
    link.conn.sendall(long_frame(link)[:20])       # the start of a long frame; the link drops
    assert link.pump(lambda: link.deployment["deframer"]._deframer.buffered > 0)
    reconnect(link)
    link.conn.sendall(link.frame(no_op(link)))
    assert link.pump(completes(link, 1))
    assert link.pump(lambda: "deframer.FrameDropped" in link.events)   # the cut frame, reported


@pytest.mark.parametrize("cut", [5, 12, 300])
def test_any_cut_point_then_reconnect_recovers_at_once(link, cut):
    link.conn.sendall(link.frame(no_op(link)) + long_frame(link)[:cut])
    assert link.pump(completes(link, 1))
    reconnect(link)
    link.conn.sendall(link.frame(no_op(link)) + link.frame(no_op(link)))
    assert link.pump(completes(link, 3))
