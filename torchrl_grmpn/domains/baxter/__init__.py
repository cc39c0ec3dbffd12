"""The 7-DoF Baxter arm domain (paper §4.3): robot model, FCL and torch collision checkers, scenes,
batched PRM*, OMPL PRM* expert, and the ``"baxter"`` dataset generator."""
from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.generator import baxter_generator
from torchrl_grmpn.domains.baxter.ompl_expert import ompl_prm_star
from torchrl_grmpn.domains.baxter.prm import batched_prm, prm_star_k
from torchrl_grmpn.domains.baxter.robot import BaxterArm, baxter_srdf_path, baxter_urdf_path
from torchrl_grmpn.domains.baxter.scene import Scene, random_scene
from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker

__all__ = [
    "BaxterArm", "FCLChecker", "TorchChecker", "Scene", "random_scene", "batched_prm", "prm_star_k",
    "ompl_prm_star", "baxter_generator", "baxter_urdf_path", "baxter_srdf_path",
]
