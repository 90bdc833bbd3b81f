"""NavCam renderer for synthetic panoramas (simulation only; the onboard program never imports it)."""
from .navcam import (Lighting, RenderedView, Scene, SensorModel, Sun, default_wedges, expose, flat_images,
                     render_panorama, render_view, rover_pose_on_terrain)
from ..stereo.body import RoverBody
from .terrain import Terrain

__all__ = ["Lighting", "RenderedView", "RoverBody", "Scene", "SensorModel", "Sun", "Terrain",
           "default_wedges", "expose", "flat_images", "render_panorama", "render_view",
           "rover_pose_on_terrain"]
