"""NavCam stereo pipeline: panorama -> radiometric correction -> SGBM -> point cloud -> orthomosaic."""
from .camera import CameraIntrinsics, StereoRig, navcam_intrinsics, navcam_rig
from .geometry import Attitude
from .io import InputError
from .panorama import Panorama, Wedge
from .radiometry import RadialFlatField, RadiometricModel, fit_flat_field

__all__ = ["Attitude", "CameraIntrinsics", "InputError", "Panorama", "RadialFlatField", "RadiometricModel",
           "StereoRig", "Wedge", "fit_flat_field", "navcam_intrinsics", "navcam_rig"]
from .disparity import Rectifier, SGBMOptions, compute_disparity  # noqa: E402
from .pipeline import (PipelineOptions, PointCloud, grids_from_points, orthomosaic_from_panorama,  # noqa: E402
                       point_cloud_from_panorama)

__all__ += ["PipelineOptions", "PointCloud", "Rectifier", "SGBMOptions", "compute_disparity",
            "grids_from_points", "orthomosaic_from_panorama", "point_cloud_from_panorama"]
