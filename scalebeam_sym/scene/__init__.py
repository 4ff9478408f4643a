"""Scenes: reading a TOML file or a dict, the keys a scene may set (``keys``), validation,
resolution into the model's values and the scene's model with its own laws (``scene``),
the names a law may not take (``law_names``), a new scene's commented text
(``template``), and the Jacobian of that resolution
(``chain``).  It may import ``errors``, ``symbols``, ``package_files``, ``evaluators``,
``numerics`` and ``loads``; nothing that runs, sweeps, writes or draws."""
from .scene import Scene, SceneError, load_scene  # noqa: F401
