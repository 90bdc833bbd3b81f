"""The Rce deployment in process, its ground link fed damaged frames over a loopback socket.

Corrupted CRCs, truncated frames and garbage between frames are reported and
dropped; the next good command still completes (read back from the downlink).
"""
import socket
import time

import pytest

from Fw.packets import build_command, constant
from Fw.runtime import Runtime
from Fw.settings import load_settings
from Fw.topology import Deployment
from Svc.Framing import FprimeDeframer, TcFramer, TmDeframer, frame
from Svc.Framing.links import CCSDS, FPRIME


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
