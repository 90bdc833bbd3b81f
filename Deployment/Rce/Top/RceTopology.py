"""configure(deployment): the RCE's instance configuration (F Prime's configureTopology)."""
from __future__ import annotations


def configure(deployment) -> None:
    settings = deployment.settings
    if settings is None:
        return
    framing = settings.get("gds", "framing")
    deployment["framer"].configure(framing)
    deployment["deframer"].configure(framing)
    if deployment.options.get("ground_link"):
        deployment["comDriver"].configure(settings.get("gds", "address"), settings.get("gds", "port"))
