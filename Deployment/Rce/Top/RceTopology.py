"""configure(deployment): the RCE's instance configuration (F Prime's configureTopology)."""
from __future__ import annotations

from Fw.runtime import US_PER_S

# rateGroupDriver.CycleOut[i] divides the base tick: [0] every tick (10 Hz), [1] every 10th (1 Hz).
RATE_GROUP_DIVIDERS = [1, 10]


def configure(deployment) -> None:
    settings = deployment.settings
    storage = deployment.storage
    if storage is not None:
        storage.mkdir(parents=True, exist_ok=True)
        deployment["prmDb"].configure(file=storage / "PrmDb.dat")
        deployment["fileUplink"].configure(storage_root=storage)
        deployment["fileDownlink"].configure(storage_root=storage)
        deployment["cmdSeq"].configure(storage_root=storage)
        # Paced by the hub's credit: more packets only while the line keeps up.
        deployment["hbsFileSend"].configure(storage_root=storage, packets_per_tick=2)
        deployment["hbsFileReceive"].configure(storage_root=storage / "from_hbs")
    # The RCE relays the HBS's commands: their opcodes come from the Hbs topology's model.
    deployment["hbsHub"].configure(remote="Hbs")
    base_hz = settings.get("runtime", "rate_group_hz") if settings else 10
    deployment["rateGroupDriver"].configure(dividers=RATE_GROUP_DIVIDERS,
                                            period_us=US_PER_S // base_hz)
    if settings is None:
        return
    framing = settings.get("gds", "framing")
    deployment["framer"].configure(framing)
    deployment["deframer"].configure(framing)
    if deployment.options.get("ground_link"):
        deployment["comDriver"].configure(settings.get("gds", "address"), settings.get("gds", "port"))
