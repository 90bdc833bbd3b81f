"""configure(deployment): the HBS's instance configuration (F Prime's configureTopology)."""
from __future__ import annotations

from Fw.runtime import US_PER_S

RATE_GROUP_DIVIDERS = [1, 10]


def configure(deployment) -> None:
    settings = deployment.settings
    storage = deployment.storage
    if storage is not None:
        storage.mkdir(parents=True, exist_ok=True)
        deployment["prmDb"].configure(file=storage / "PrmDb.dat")
        deployment["fileUplink"].configure(storage_root=storage)
        # Paced by the hub's credit: more packets only while the line keeps up.
        deployment["fileDownlink"].configure(storage_root=storage, packets_per_tick=2)
    base_hz = settings.get("runtime", "rate_group_hz") if settings else 10
    deployment["rateGroupDriver"].configure(dividers=RATE_GROUP_DIVIDERS,
                                            period_us=US_PER_S // base_hz)
