"""configure(deployment): the HBS's instance configuration (F Prime's configureTopology)."""
from __future__ import annotations

from Deployment.services import FILE_CONFIRM_TIMEOUT_S, LINE_FRAME_PAYLOAD, configure_services


def configure(deployment) -> None:
    configure_services(deployment)
    deployment["rceUart"].configure(max_frame_payload=LINE_FRAME_PAYLOAD)
    if deployment.storage is not None:
        # Paced by the hub's credit: more packets only while the line keeps up.
        deployment["fileDownlink"].configure(storage_root=deployment.storage, packets_per_tick=2,
                                             confirm_timeout_s=FILE_CONFIRM_TIMEOUT_S)
        deployment["fpySeq"].configure(storage_root=deployment.storage)
        deployment["integrity"].configure(storage_root=deployment.storage)
        settings = deployment.settings
        deployment["locLauncher"].configure(
            storage_root=deployment.storage,
            allow_degraded=settings.get("sandbox", "allow_degraded") if settings else False)
        deployment["fileReceiver"].configure(storage_root=deployment.storage)
