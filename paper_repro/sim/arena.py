"""Open water over a sandy seafloor: lighting, water colour, fast offscreen settings."""

from __future__ import annotations

from dm_control import composer, mjcf

from paper_repro.config import CameraConfig

FLOOR_HALF_SIZE = 60.0  # m


class OceanArena(composer.Arena):
    """The composer arena: seafloor plane at z = 0, a sun from above and water-coloured open water."""

    def _build(self, name: str = "ocean", water_rgb=CameraConfig().fog_rgb) -> None:  # noqa: D401
        root = mjcf.RootElement(model=name)
        self._mjcf_root = root
        root.compiler.angle = "radian"
        # MuJoCo's own fluid model stays off (density 0): buoyancy and damping are ours.
        root.option.density = 0.0
        root.option.viscosity = 0.0
        # No shadows, no multisampling: ~15x faster offscreen frames on a CPU (Mesa).
        root.visual.quality.shadowsize = 0
        root.visual.quality.offsamples = 0
        root.visual.quality.numslices = 16  # coarser round shapes: 2x faster frames
        root.visual.quality.numstacks = 10
        getattr(root.visual, "global").offwidth = 1280
        getattr(root.visual, "global").offheight = 960
        root.visual.headlight.ambient = [0.35, 0.38, 0.4]
        root.visual.headlight.diffuse = [0.45, 0.45, 0.45]
        root.visual.headlight.specular = [0.05, 0.05, 0.05]
        root.visual.map.znear = 0.01
        root.visual.map.zfar = 5.0
        root.statistic.extent = 30.0
        root.statistic.center = [8, 0, 2]
        # Open water looks like the water colour at any fog density (what infinitely deep water
        # backscatters, sim/fog.py), so the clear image has no sky that fog would suddenly replace.
        water = list(water_rgb)
        root.asset.add("texture", name="skybox", type="skybox", builtin="flat", rgb1=water, rgb2=water,
                       width=8, height=8)
        sand = root.asset.add("texture", name="sand", type="2d", builtin="checker", width=256, height=256,
                              rgb1=[0.76, 0.70, 0.5], rgb2=[0.66, 0.6, 0.42], mark="random",
                              markrgb=[0.5, 0.45, 0.3], random=0.05)
        floor_material = root.asset.add("material", name="sand", texture=sand, texrepeat=[30, 30],
                                        reflectance=0.0)
        self._floor = root.worldbody.add(
            "geom", name="seafloor", type="plane", size=[FLOOR_HALF_SIZE, FLOOR_HALF_SIZE, 4.0],
            material=floor_material, contype=1, conaffinity=1, group=0,
        )
        root.worldbody.add("light", name="sun", directional=True, pos=[0, 0, 30], dir=[0.2, 0.1, -1],
                           diffuse=[0.55, 0.6, 0.62], specular=[0.05, 0.05, 0.05], castshadow=False)

    @property
    def floor(self):
        return self._floor
