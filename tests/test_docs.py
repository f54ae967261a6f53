"""The documentation site: it builds with ``mkdocs build --strict``, and its pages agree with the code.

The build itself fails on any warning (``strict: true`` and the ``validation`` settings in
``mkdocs.yml``): a broken link or anchor, a page left out of the nav, a snippet file that does not
exist, a docstring that does not render. The other tests check what the build cannot: that every
tutorial script is shown on a page, every image exists, every module has an API page, and the
numbers of the environment reference are the code's.
"""

from __future__ import annotations

import ast
import dataclasses
import html
import os
import pkgutil
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

import gym_spacearm
import sb3_snn
import spacearm_lab
from gym_spacearm.control import ControlConfig
from gym_spacearm.curriculum import DEFAULT_STAGES
from gym_spacearm.rewards import REWARD_TERMS, RewardConfig
from gym_spacearm.start import ResetConfig

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TUTORIALS = sorted((DOCS / "tutorials").glob("*.py"))
#: Images this size or larger are not commit-sized.
MAX_IMAGE_BYTES = 200 * 1024


def _pages() -> list[Path]:
    return sorted(DOCS.rglob("*.md"))


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once for this module with ``mkdocs build --strict``."""
    site_dir = tmp_path_factory.mktemp("site")
    start = time.perf_counter()
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site_dir)],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"},
    )
    assert result.returncode == 0, f"mkdocs build --strict failed:\n{result.stdout}\n{result.stderr}"
    print(f"mkdocs build --strict: {time.perf_counter() - start:.1f} s")
    return site_dir


def test_mkdocs_build_strict_succeeds(site):
    assert (site / "index.html").is_file()
    assert (site / "getting-started" / "index.html").is_file()


def test_math_is_typeset_by_the_katex_shipped_with_the_site(site):
    """Equations are arithmatex markup, typeset by docs/assets/katex: no page loads a script or a
    stylesheet from elsewhere, and every file the pages name is in the site."""
    page = (site / "environment" / "index.html").read_text()
    assert page.count('class="arithmatex"') >= 10
    assert r"\sum_{i=1}^{3} \alpha_i" in html.unescape(page)
    for built in site.rglob("index.html"):
        text = built.read_text()
        for url in re.findall(r'<(?:script|link)[^>]*(?:src|href)="([^"]+)"', text):
            assert not re.match(r"(https?:)?//", url), f"{built.relative_to(site)} loads {url} at view time"
        for name in ("katex.min.js", "contrib/auto-render.min.js", "render-math.js", "katex.min.css"):
            assert f"assets/katex/{name}" in text, f"{built.relative_to(site)} lacks assets/katex/{name}"
    for name in ("katex.min.js", "contrib/auto-render.min.js", "render-math.js", "katex.min.css",
                 "fonts/KaTeX_Main-Regular.woff2", "LICENSE"):
        assert (site / "assets" / "katex" / name).is_file(), name


def test_result_figures_have_one_copy_and_the_site_shows_it(site):
    """A figure under results/ is on the site as that file (docs/scripts/results_figures.py), the page's
    GitHub link ../results/... resolved to it; docs/ keeps no byte-identical copy of any result."""
    import hashlib

    digest = lambda p: hashlib.sha256(p.read_bytes()).hexdigest()  # noqa: E731
    figures = [p for p in (ROOT / "results").rglob("*.png")]
    assert figures
    for path in figures:
        assert (site / path.relative_to(ROOT)).read_bytes() == path.read_bytes()
    results_files = {digest(p) for p in (ROOT / "results").rglob("*") if p.is_file()}
    copies = [p for p in (ROOT / "docs").rglob("*") if p.is_file() and digest(p) in results_files]
    assert not copies, f"byte-identical copies of results/ files in docs/: {copies}"
    page = (site / "results" / "index.html").read_text()
    assert 'src="study_microgravity/success.png"' in page   # ../results/study_microgravity/success.png, docs/results.md


@pytest.mark.parametrize("module, symbols", [
    ("gym_spacearm.env", ["gym_spacearm.env.SpaceArmGraspEnv"]),
    ("gym_spacearm.control", ["gym_spacearm.control.ControlConfig", "gym_spacearm.control.HOME_ARM_QPOS"]),
    ("gym_spacearm.kernels", ["gym_spacearm.kernels.world_control", "gym_spacearm.kernels.world_frame"]),
    ("gym_spacearm.engine", ["gym_spacearm.engine.GraspEngine", "gym_spacearm.engine.TaskSettings"]),
    ("gym_spacearm.backend", ["gym_spacearm.backend.BatchBackend", "gym_spacearm.backend.DataBackend"]),
    ("gym_spacearm.layout", ["gym_spacearm.layout.Layout", "gym_spacearm.layout.GEOMETRY"]),
    ("gym_spacearm.rewards", ["gym_spacearm.rewards.RewardConfig", "gym_spacearm.rewards.r_geo",
                              "gym_spacearm.rewards.RewardConfig.geo_mean_width"]),
    ("gym_spacearm.curriculum", ["gym_spacearm.curriculum.Stage", "gym_spacearm.curriculum.DEFAULT_STAGES"]),
    ("sb3_snn.curriculum", ["sb3_snn.curriculum.CurriculumSchedule"]),
    ("sb3_snn.policy", ["sb3_snn.policy.SNNPolicy", "sb3_snn.policy.ANNPolicy",
                        "sb3_snn.policy.SNNPolicy.calibrate_init"]),
    ("sb3_snn.neurons", ["sb3_snn.neurons.LIF", "sb3_snn.neurons.NonSpikingLIF"]),
    ("sb3_snn.energy", ["sb3_snn.energy.snn_energy", "sb3_snn.energy.estimate_policy_energy"]),
    ("sb3_snn.callbacks", ["sb3_snn.callbacks.CurriculumCallback", "sb3_snn.callbacks.EnergyCallback"]),
])
def test_api_pages_document_the_symbols(site, module, symbols):
    html = (site / "api" / module / "index.html").read_text()
    for symbol in symbols:
        assert f'id="{symbol}"' in html, f"{symbol} has no entry on the API page of {module}"


def test_api_pages_render_sphinx_fields_and_no_rest_roles(site):
    html = (site / "api" / "sb3_snn.policy" / "index.html").read_text()
    # `:param init_firing_rate:` of SNNPolicy, rendered as a parameter table row
    assert "init_firing_rate" in html and "Parameters:" in html
    for page in (site / "api").glob("*/index.html"):
        text = page.read_text()
        assert not re.search(r":(class|func|meth|data|mod|attr):`", text), f"a reST role was left in {page}"
        assert ".. code-block::" not in text, page


def test_tutorial_pages_show_the_scripts(site):
    for script in TUTORIALS:
        page = (site / "tutorials" / script.stem / "index.html").read_text()
        text = html.unescape(re.sub(r"<[^>]+>", "", page))        # the code, without the highlighting
        for line in script.read_text().splitlines():
            assert line.strip() in text, f"{script.name} is not on its page: missing {line!r}"


def test_policy_page_has_the_network_diagram(site):
    assert 'class="mermaid"' in (site / "policy" / "index.html").read_text()


def test_every_tutorial_script_is_included_by_a_page():
    assert TUTORIALS, "no tutorial scripts found"
    included = {match for page in _pages()
                for match in re.findall(r'--8<-- "(docs/tutorials/[^"]+)"', page.read_text())}
    for script in TUTORIALS:
        assert script.relative_to(ROOT).as_posix() in included, f"no docs page includes {script.name}"
    for path in included:
        assert (ROOT / path).is_file(), f"a page includes the missing file {path}"


def test_tutorials_have_a_docstring_and_take_their_budget_from_a_flag_or_the_environment():
    for script in TUTORIALS:
        source = script.read_text()
        assert ast.get_docstring(ast.parse(source)), f"{script.name} has no module docstring"
        assert "--total-timesteps" in source and "SPACEARM_TUTORIAL_TIMESTEPS" in source, script.name


def _image_references(path: Path) -> list[str]:
    text = path.read_text()
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)", text) + re.findall(r'<img[^>]+src="([^"]+)"', text)


def test_every_referenced_image_exists_and_is_small():
    referenced = set()
    for page in [*_pages(), ROOT / "README.md"]:
        for ref in _image_references(page):
            if re.match(r"[a-z]+://", ref):
                continue
            image = (page.parent / ref).resolve()
            assert image.is_file(), f"{page.relative_to(ROOT)} shows {ref}, which does not exist"
            referenced.add(image)
    assert referenced, "no images referenced"
    for image in referenced:
        assert image.stat().st_size < MAX_IMAGE_BYTES, f"{image.name} is over {MAX_IMAGE_BYTES // 1024} KiB"


def test_every_module_has_an_api_page_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text()
    for package in (gym_spacearm, sb3_snn, spacearm_lab):
        modules = [package.__name__] + [
            f"{package.__name__}.{info.name}" for info in pkgutil.iter_modules(package.__path__)
            if not info.name.startswith("_")]
        for module in modules:
            page = DOCS / "api" / f"{module}.md"
            assert page.is_file(), f"{module} has no API page: add {page.relative_to(ROOT)} with '::: {module}'"
            assert re.search(rf"^::: {re.escape(module)}\s*$", page.read_text(), re.M), page
            assert f"api/{module}.md" in nav, f"{page.relative_to(ROOT)} is not in the nav of mkdocs.yml"


# ---------------------------------------------------------------------------- the reference and the code

def _field_values() -> dict[str, float]:
    values = {}
    for config in (RewardConfig(), ControlConfig(), ResetConfig()):
        for f in dataclasses.fields(config):
            value = getattr(config, f.name)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                values[f.name] = float(value)
    return values


def test_environment_reference_parameters_are_the_code_defaults():
    """Every ``name = value`` of a ``RewardConfig``/``ControlConfig``/``ResetConfig`` field in the page."""
    text = (DOCS / "environment.md").read_text()
    fields = _field_values()
    quoted = re.findall(r"`(\w+) = (-?\d+(?:\.\d+)?)`", text)
    checked = [(name, float(value)) for name, value in quoted if name in fields]
    assert len(checked) >= 30, f"expected the reward, control and reset parameters, found {checked}"
    wrong = [(name, value, fields[name]) for name, value in checked if value != pytest.approx(fields[name])]
    assert not wrong, f"environment.md (name, page, code): {wrong}"


def test_environment_reference_stage_weights_are_default_stages():
    text = (DOCS / "environment.md").read_text()
    section = text.split("## Curriculum: the two channels")[1].split("\n## ")[0].split("### Success criteria")[0]
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `(\w+)` \|(.*)\|\s*$", section, re.M)}
    assert set(rows) == set(REWARD_TERMS), f"the stage table's terms {sorted(rows)} are not {REWARD_TERMS}"
    for term, cells in rows.items():
        weights = [float(c) for c in cells.split("|")]
        assert weights == [stage.reward_weights[term] for stage in DEFAULT_STAGES], term
    criteria = re.search(r"^\| \*\*success criterion\*\* \|(.*)\|\s*$", section, re.M).group(1)
    assert [c.strip(" `") for c in criteria.split("|")] == [stage.success_key for stage in DEFAULT_STAGES]
    for k, stage in enumerate(DEFAULT_STAGES, start=1):
        assert f"Stage {k} `{stage.name}`" in section


def test_environment_reference_observation_sizes(make_env):
    text = (DOCS / "environment.md").read_text()
    sizes = {mode: make_env(obs_mode=mode).observation_space for mode in ("multimodal", "unimodal", "dict")}
    assert f"| {sizes['multimodal'].shape[0]} |" in text and f"| {sizes['unimodal'].shape[0]} |" in text
    d = sizes["dict"]
    assert f"{d['geometry'].shape[0]} + {d['tactile'].shape[0]} + {d['semantic'].shape[0]}" in text
