# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.6
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # The data: simulated Kinect V2 desk scans

# %% tags=["parameters", "hide-cell"]
# Parameters of the full profile (the paper-sized run). papermill overrides them; the
# smoke profile of the tests sets the values in PROFILES below.
profile = "full"
output_dir = ""          # where CSV/PNG results go; empty means build/results
n_scenes = 30          # scenes for the statistics (the paper's test set has 30 of 10 objects)
n_objects = 10         # objects per scene (paper: 10)
example_seed = 7       # the scene shown below (a training seed, never a test seed)
PROFILES = {   # the other profiles: the values each one changes (python -m repro.reproduce --profile NAME)
    "smoke": {
        "n_scenes": 2,
        "n_objects": 4,
    },
}

# %% [markdown]
# The paper's experiments (Sec. 4.1) use single depth views from a Microsoft Kinect V2 of
# objects standing on a desk: 30 tests of 10 objects each, every object a hexahedron,
# cylinder or sphere between 10 × 5 × 10 and 25 × 17 × 31 cm (width × height × depth),
# no object touching or hiding another. Those recordings are not public, so this chapter
# builds a scanner that produces the same kind of data, with ground truth the original
# never had: for every pixel, which object, which surface and which primitive it shows.
#
# **What a Kinect V2 sees.** The depth camera is a time-of-flight sensor of 512 × 424
# pixels with a 70.6° × 60° field of view, measuring from about 0.5 m to 4.5 m. Its
# errors grow with distance and, strongly, with the angle at which a surface is seen;
# returns vanish at grazing angles and along depth edges ("flying pixels" filtered out by
# the driver).
#
# **How we simulate it** (`repro.scene`, `repro.camera`):
#
# 1. *Sampling.* A camera 0.8–1.5 m from the desk centre looks down at 30–60° (both drawn
#    per scene; the paper gives no pose, these bracket a sensor on a stand over a desk).
#    Objects are placed by rejection under random pixels: a footprint gap of 2 cm (no
#    contact), projected bounding boxes inside the image and apart from each other (so no
#    object can occlude another). The number of tries is bounded: an impossible request
#    is an error, not a hang.
# 2. *Exact ray casting.* Every pixel's ray, through the exact Kinect V2 intrinsics, is
#    intersected with the desk and with the true shape of each object whose projected
#    box covers the pixel. The nearest hit gives the depth and says which face was hit,
#    hence the surface id and the surface primitive (Figure 1 of the paper: a
#    hexahedron's faces are rectangles; a cylinder shows disks and a cylindrical surface;
#    a sphere a spherical cap).
# 3. *Colour*, for the pictures only: each object's colour (the desk's on the desk),
#    darker as the ray meets the surface more obliquely. (Earlier versions rasterized it
#    with pybullet's CPU renderer, which tessellates curved shapes and took a fifth of a
#    scan's time; a test still holds the exact hits against that rasterizer.)
# 4. *Noise* (switchable): the Kinect V2 model of Fankhauser et al. (2015), below.

# %%
import pandas as pd
from pathlib import Path
from IPython.display import display

from repro import paths, plots, prose
from repro.camera import KINECT_V2, KinectV2Noise
from repro.data.scans import load_or_simulate
from repro.data.seeds import train_seeds
from repro.data.statistics import summarize, surface_statistics
from repro.scene import SceneConfig, simulate

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
cfg = SceneConfig(n_objects=n_objects)
k = KINECT_V2
print(f"Kinect V2 depth camera: {k.width} × {k.height} pixels, focal lengths {k.fx:.1f} / {k.fy:.1f} px, "
      f"principal point ({k.cx:.1f}, {k.cy:.1f}), field of view {k.fov_deg[0]:.1f}° × {k.fov_deg[1]:.1f}°")

# %% [markdown]
# ## The noise model
#
# Fankhauser, Bloesch, Rodriguez, Kaestner, Hutter and Siegwart ("Kinect v2 for mobile
# robot navigation: evaluation and modeling", ICAR 2015) measured the sensor's axial
# noise and fitted
#
# $$\sigma_z(z, \theta) = 1.5 - 0.5 z + 0.3 z^2 + 0.1\, z^{3/2} \frac{\theta^2}{(\pi/2 - \theta)^2}\ \text{mm}$$
#
# with $z$ the depth in metres and $\theta$ the angle between the viewing ray and the
# surface normal. They found the lateral noise to be of the order of a pixel and nearly
# independent of distance; we shift each point by a Gaussian of 0.5 pixel in the image
# plane (our choice). Returns drop out with a probability that rises from 0 at 75° to 1
# at 87° incidence and with probability 0.5 next to a depth jump of more than 2 cm
# (our choices, matching the ragged silhouettes of real Kinect V2 frames).

# %% mystnb={"figure": {"caption": "The axial depth noise of our Kinect V2 model: its standard deviation (millimetres) against depth, one curve per incidence angle \u03b8 between the ray and the surface normal; the lateral noise and the dropped returns are not drawn.", "name": "fig-noise-model"}, "image": {"alt": "Line plot: axial depth noise in millimetres rising with depth, steeper for larger incidence angles."}}
fig = plots.noise_model()

# %% [markdown]
# ## One scene
#
# Colour image, depth image (white where no return came back) and the ground-truth
# surface primitive of every pixel.

# %% mystnb={"figure": {"caption": "One simulated scene. Top left: the colour image the renderer draws beside the depth; top right: the depth image (colour bar in metres, white where no return came back); bottom: the true surface primitive of every pixel (desk and background light grey).", "name": "fig-scan-overview"}, "image": {"alt": "Three panels of one desk scene: colour image, depth image, and a label image coloured by surface primitive."}}
scan = simulate(example_seed, cfg)
fig = plots.scan_overview(scan)

# %% mystnb={"figure": {"caption": "The same scan as a point cloud in the desk's frame (every third pixel), the objects' points coloured by their true surface primitive as in the previous figure, the desk grey.", "name": "fig-point-cloud"}, "image": {"alt": "3-D scatter plot of the scene's points, object surfaces coloured by surface primitive."}}
fig = plots.point_cloud(scan)

# %% tags=["hide-input"]
objects = pd.DataFrame(scan.meta["objects"])[["primitive", "extents"]]
objects["extents (cm)"] = objects.pop("extents").map(lambda e: " × ".join(f"{100 * x:.1f}" for x in e))
objects.index = pd.RangeIndex(1, len(objects) + 1, name="object")
display(prose.table(objects, name="tab-scene-objects", caption=(
    "The objects of the scene above: their object primitive and their size along their own "
    "axes in centimetres (a box's three edges; a cylinder's diameter twice, then its length; "
    "a sphere's diameter three times).")))

# %% [markdown]
# ## How much of each surface the sensor sees
#
# The network of chapter 3 learns from these surfaces, so it matters how many pixels each
# kind gets. Statistics over {glue:md}`stat_scenes` generated training scenes (seeds
# disjoint from the test scenes of the experiments): per object, how many pixels it gets
# (median, 10th and 90th percentile) and how many of its surfaces are visible; per
# surface, the same for the pixels.

# %% tags=["hide-input"]
scans = list(load_or_simulate(train_seeds(n_scenes), cfg))
surfaces = surface_statistics(scans)
per_object, per_surface = summarize(surfaces)
names = {"count": "seen", "median_pixels": "median pixels", "p10_pixels": "10th pct", "p90_pixels": "90th pct",
         "mean_visible_surfaces": "visible surfaces (mean)"}
display(prose.table(prose.tidy(per_object.set_index("object_primitive").rename(columns=names)
                               .rename_axis("object").round(1), 1), name="tab-pixels-objects", caption=(
    "Pixels per object over the training scenes, by object primitive. *seen*: how many objects "
    "of the kind the scenes hold; *median pixels*, *10th pct*, *90th pct*: the median and the "
    "10th and 90th percentiles of the pixels an object gets; *visible surfaces (mean)*: how "
    "many of its surfaces show at least one pixel, on average.")))
display(prose.table(prose.tidy(per_surface.set_index("surface_primitive").rename(columns=names)
                               .rename_axis("surface").round(1), 1), name="tab-pixels-surfaces", caption=(
    "Pixels per visible surface over the same scenes, by surface primitive; the columns as in "
    "the previous table.")))
prose.glue(stat_scenes=prose.num(n_scenes))
per_surface.assign(table="per surface").to_csv(out / "scan_statistics_surfaces.csv", index=False)
per_object.assign(table="per object").to_csv(out / "scan_statistics_objects.csv", index=False)

# %% mystnb={"figure": {"caption": "How many pixels the sensor gives each surface (left, by surface primitive, log scale) and each object (right, by object primitive) over the generated training scenes. Boxes: the middle half of the surfaces or objects, the line inside the median, whiskers to 1.5 box lengths (outliers not drawn).", "name": "fig-pixels"}, "image": {"alt": "Two box plots of visible pixels per surface and per object, by primitive."}}
fig = plots.pixels_by_primitive(surfaces)
fig.savefig(out / "scan_statistics.png", dpi=120)

# %% [markdown]
# Spheres show one cap and cylinders usually two surfaces; a box shows up to three
# rectangles, the top one largest. Small surfaces (a box's side seen almost edge-on, the
# disk of a lying cylinder) have few pixels: those are the hard cases for segmentation
# (chapter 2) and classification (chapter 3).
#
# **Scan files.** `repro simulate --seed S --objects K --out scan.npz` writes one scan in
# the layout documented in the README (points, intrinsics, camera pose and the four
# ground-truth label images); `repro.io.load_scan` also reads other tools' PCD/PLY files.
