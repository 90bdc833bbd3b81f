"""configure(deployment): the RCE's instance configuration (F Prime's configureTopology)."""
from __future__ import annotations

from Deployment.services import FILE_CONFIRM_TIMEOUT_S, LINE_FRAME_PAYLOAD, configure_services

# Longest a sequenced command may take to complete (s): above the longest HELO operation a
# plan holds (a 2 MB image set to the HBS is ~4 minutes at 10 KB/s; a flag wait for the
# localizer's two runs and reboot, several).
SEQUENCE_COMMAND_TIMEOUT_S = 3600


def configure(deployment) -> None:
    configure_services(deployment)
    deployment["hbsUart"].configure(max_frame_payload=LINE_FRAME_PAYLOAD)
    storage = deployment.storage
    if storage is not None:
        deployment["fileDownlink"].configure(storage_root=storage)
        deployment["fpySeq"].configure(storage_root=storage)
        # Paced by the hub's credit: more packets only while the line keeps up.
        deployment["hbsFileSend"].configure(storage_root=storage, packets_per_tick=2,
                                            confirm_timeout_s=FILE_CONFIRM_TIMEOUT_S)
        deployment["hbsFileReceive"].configure(storage_root=storage / "from_hbs")
        # Mobility: file names resolve in the RCE's storage, the seed is kept there.
        deployment["mobility"].configure(storage_root=storage)
        # A HELO command completes only when its work is done, minutes later (each bounds
        # itself): the sequencer's guard against a lost completion sits well above them.
        deployment["cmdSeq"].configure(storage_root=storage, timeout_s=SEQUENCE_COMMAND_TIMEOUT_S)
        deployment["heloManager"].configure(storage_root=storage)
        # NavCam: panoramas are stored under navcam/<name>/ in the RCE's storage.
        deployment["navCam"].configure(storage_root=storage)
    # The RCE relays the HBS's commands: their opcodes come from the Hbs topology's model.
    deployment["hbsHub"].configure(remote="Hbs")
    settings = deployment.settings
    if settings is None:
        return
    framing = settings.get("gds", "framing")
    deployment["framer"].configure(framing)
    deployment["deframer"].configure(framing)
    if deployment.options.get("ground_link"):
        deployment["comDriver"].configure(settings.get("gds", "address"), settings.get("gds", "port"))
