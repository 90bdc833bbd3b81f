"""Configuration shared by the deployments' standard services."""
from __future__ import annotations

from Drv.SimUart.wire import MAX_PAYLOAD
from Fw.runtime import US_PER_S

# rateGroupDriver.CycleOut[i] divides the base tick: [0] every tick (10 Hz), [1] every 10th (1 Hz).
RATE_GROUP_DIVIDERS = [1, 10]

# A file sent to the other deployment succeeds only once its receiver confirms it; no answer
# this long after END fails it (the receiver gives up on a silent transfer after 60 s).
FILE_CONFIRM_TIMEOUT_S = 30

# The RCE-HBS line's UART frames carry up to the wire format's largest payload (4095 bytes, not
# the driver's default 512). Every frame costs 16 bytes (Drv/SimUart/docs/sdd.md, section 4): 3.1 %
# of the line at 512, 0.4 % at 4095. Smaller frames buy no resilience here: a frame lost on the
# line loses the HELO segment it carries, and HELO resends that segment's whole 50 KiB chunk
# whatever the frame size. Measured in Ground/bench_navcam (the panorama's line time).
LINE_FRAME_PAYLOAD = MAX_PAYLOAD

# Channels that count the downlink's own traffic, by component: each telemetry packet changes
# them, so sent like other channels they would cause the next packet, and the next, a 1 Hz
# stream for ever. tlmChan sends them with the next packet that carries other news instead
# (Svc/TlmChan/docs/sdd.md, "companion channels").
LINK_STATISTICS = {
    "Svc.Framer": ("PacketsFramed", "BytesFramed"),
    "Svc.SerialHub": ("MessagesSent", "MessagesReceived", "Backlog"),
    "Drv.SimUart": ("BytesSent", "BytesReceived", "FramesSent", "FramesReceived",
                    "TxBufferHighWater"),
    "Drv.TcpClient": ("BytesSent", "BytesReceived"),
}


def link_statistics(deployment) -> list[int]:
    """The ids of LINK_STATISTICS channels of the deployment's instances (from the model)."""
    ids = []
    for component in deployment.instances.values():
        names = LINK_STATISTICS.get(component.SPEC.qualified_name, ())
        ids.extend(component.base_id + channel.id for channel in component.SPEC.channels.values()
                   if channel.name in names)
    return ids


def configure_services(deployment) -> None:
    """Parameter file and file transfer in the deployment's storage; the rate groups."""
    storage = deployment.storage
    if storage is not None:
        storage.mkdir(parents=True, exist_ok=True)
        deployment["prmDb"].configure(file=storage / "PrmDb.dat")
        # As F Prime's setupTopology: the file is read explicitly, before loadParameters.
        deployment["prmDb"].readParamFile()
        deployment["fileUplink"].configure(storage_root=storage)
    deployment["tlmChan"].configure(companions=link_statistics(deployment))
    settings = deployment.settings
    base_hz = settings.get("runtime", "rate_group_hz") if settings else 10
    idle_cycles = settings.get("runtime", "idle_cycles") if settings else "skip"
    deployment["rateGroupDriver"].configure(dividers=RATE_GROUP_DIVIDERS,
                                            period_us=US_PER_S // base_hz,
                                            idle_cycles=idle_cycles)
