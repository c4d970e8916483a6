"""The explorer: a cell recomputed bitwise from the stored scene, box scenes, the server's refusals
(no token, a foreign Origin, a rebinding Host, a path from the client), and the page in a real
headless Chromium (hover, click, recompute, box, two atlases, a 201 x 201 atlas)."""
import json
import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import h5py
import numpy as np
import pytest

from harness import synthetic
from harness.workers import sleeper
from stickslip_core.atlas import open_atlas
from stickslip_core.explore.jobs import recompute_cell
from stickslip_core.explore.server import Explorer
from stickslip_core.explore.views import AtlasView
from stickslip_core.scene import Scene, load_scene

CI = os.environ.get("CI", "").lower() == "true"


@pytest.fixture(scope="module")
def atlases(tmp_path_factory):
    """The packaged tiny map (smoothed friction), its dry-friction twin over the same grid, and a
    1-D follow-both line (each point starts from the previous one's end)."""
    d = tmp_path_factory.mktemp("atlases")
    tiny = synthetic.build(synthetic.tiny_document(), d / "tiny.nc")
    dry = synthetic.tiny_document()
    dry.update(name="tiny_dry", system="stickslip_exact", params={},
               title="Tiny xi2 x gamma map of the stick-slip oscillator (dry friction, short times)")
    dry["settings"]["method"] = "exact"
    dry = synthetic.build(dry, d / "tiny_dry.nc")
    line = synthetic.tiny_document()
    line.update(name="line", params={"eps": 100.0, "gamma": 0.3}, mode="follow", follow={"direction": "both"},
                sweep=[{"param": "xi2", "linspace": [0.8, 1.6, 4]}])
    line = synthetic.build(line, d / "line.nc")
    return {"tiny": tiny, "dry": dry, "line": line}


def _recompute(path, index, branch, tmp_path):
    recompute_cell(str(path), list(index), branch, str(tmp_path))
    return json.loads((tmp_path / "result.json").read_text())


def test_a_recomputed_cell_is_bitwise_the_stored_one_and_its_figures_are_drawn(atlases, tmp_path):
    res = _recompute(atlases["tiny"], (2, 3), None, tmp_path)
    assert res["ok"], res
    assert res["same"] and res["differences"] == []
    assert set(res["figures"]) >= {"time_history", "phase_portraits", "poincare_map"}
    for name in res["figures"]:
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000


def test_a_follow_cell_is_recomputed_from_the_end_state_of_the_previous_point(atlases, tmp_path):
    """Mode follow: the third point of the down branch starts where the second ended; recomputing
    it from the stored x_start reproduces it, and x_start is the previous cell's x_final."""
    view = AtlasView(atlases["line"], "a0")
    ds = view.ds.sel(branch="down")
    assert np.array_equal(ds.x_start.isel(xi2=1).values, ds.x_final.isel(xi2=2).values)
    res = _recompute(atlases["line"], (1,), "down", tmp_path)
    assert res["ok"] and res["same"], res


def test_a_stored_value_that_the_recomputation_does_not_give_is_named_with_both_values(atlases, tmp_path):
    altered = tmp_path / "altered.nc"
    altered.write_bytes(Path(atlases["tiny"]).read_bytes())
    with h5py.File(altered, "r+") as f:
        f["lambda_max"][2, 3] = f["lambda_max"][2, 3] + 1e-9
    res = _recompute(altered, (2, 3), None, tmp_path)
    assert res["ok"] and not res["same"]
    assert [d["name"] for d in res["differences"]] == ["lambda_max"]
    assert res["differences"][0]["max_abs"] == pytest.approx(1e-9, rel=1e-3)


def test_a_basin_atlas_gets_a_basin_layer_split_on_the_line_x_equals_zero(tmp_path):
    """The bistable flow x' = x - x^3, y' = -y: the cells left of x = 0 are one attractor's basin,
    those right of it the other's (the analytic boundary), with fractions 11/21 and 10/21."""
    doc = {"name": "bistable", "system": "bistable",
           "sweep": [{"state": "x", "linspace": [-1.05, 0.95, 21]}, {"state": "y", "linspace": [-1.0, 1.0, 11]}],
           "needs": ["poincare"], "settings": {"transient": 20, "time": 20, "stop_when_periodic": True}}
    view = AtlasView(synthetic.build(doc, tmp_path / "bistable.nc"), "a0")
    assert "basin" in view.meta()["layers"]
    ids, key = view.layer("basin")
    x = view.ds.x.values
    assert ids.shape == (11, 21)                        # (y, x), as every 2-D layer
    left, right = np.unique(ids[:, x < 0]), np.unique(ids[:, x > 0])
    assert len(left) == 1 and len(right) == 1 and left[0] != right[0]
    assert key["names"][int(left[0])].endswith(f"{11 / 21:.3f} +- {np.sqrt(11 / 21 * 10 / 21 / 231):.3f}")
    assert all("equilibrium" in n for n in key["names"]) and all(c.startswith("#") for c in key["colours"])


@pytest.fixture(scope="module")
def bautin(tmp_path_factory):
    """A one-parameter atlas of the Bautin normal form and the branch of its cycles continued
    through the fold at lam = -1/4 (``stickslip continue``'s branch file)."""
    from stickslip_core import continuation as C
    from stickslip_core.atlas import write_netcdf
    from stickslip_core.settings import Settings
    d = tmp_path_factory.mktemp("bautin")
    doc = {"name": "bautin_line", "system": "bautin", "x0": [1.0, 0.0],
           "sweep": [{"param": "lam", "linspace": [-0.24, -0.02, 8]}], "needs": ["regime", "poincare"],
           "settings": {"transient": 60, "time": 30, "max_poincare": 8, "rtol": 1e-10, "atol": 1e-12}}
    atlas = synthetic.build(doc, d / "line.nc")
    q = (1 + np.sqrt(1 + 4 * -0.1)) / 2
    br = C.continue_cycle("bautin", {"lam": -0.1}, [np.sqrt(q), 0.0], 1, "lam", Settings(rtol=1e-10, atol=1e-12),
                          2 * np.pi, direction=-1, p_min=-0.3, p_max=0.05, ds=0.02, max_points=80)
    return atlas, write_netcdf(br.to_dataset(), d / "branch.nc")


def test_a_continued_branch_lies_on_the_atlas_points_and_is_stable_where_theory_says(bautin, tmp_path):
    """Brute force against continuation: every stored section point of the atlas (the outer,
    stable cycle, x = r = sqrt(q), q = (1 + sqrt(1 + 4 lam)) / 2) lies on the branch's stable
    part; the branch is stable exactly where q > 1/2 (Kuznetsov 2004, sec. 8.3)."""
    atlas, branch = bautin
    ex = Explorer([atlas], tmp_path / "scenes", branches=[branch])
    try:
        assert ex.atlases()["atlases"][0]["continuation"] == 1
        (curve,) = ex.continuation({"atlas": ["a0"], "coordinate": ["x"]})["curves"]
    finally:
        ex.close()
    lam, x, stable = np.array(curve["x"]), np.array(curve["y"][0], float), np.array(curve["stable"])
    assert np.array_equal(stable, x ** 2 > 0.5)

    def radius(lam, sign):          # the cycles r = sqrt(q), q = (1 +- sqrt(1 + 4 lam)) / 2
        return np.sqrt((1 + sign * np.sqrt(np.maximum(1 + 4 * lam, 0))) / 2)
    ok = lam < -1e-3
    assert np.allclose(x[ok], np.where(stable, radius(lam, 1), radius(lam, -1))[ok], atol=1e-6)
    view = AtlasView(atlas, "a0")
    for k, lam_k in enumerate(view.ds.lam.values):       # the brute-force points: the outer, stable cycle
        pts = view.ds.poincare.isel(lam=k).sel(state="x").values
        pts = pts[np.isfinite(pts)]
        assert pts.size and np.max(np.abs(pts - radius(lam_k, 1))) < 1e-6
        assert lam.min() <= lam_k <= lam.max()          # within the branch's range, drawn over them
    with pytest.raises(Exception) as exc:
        Explorer([view.path], tmp_path / "s2", branches=[atlas])       # an atlas is not a branch file
    assert getattr(exc.value, "field", None) == "--branches"


def test_a_box_scene_keeps_the_settings_and_spans_the_box(atlases):
    view = AtlasView(atlases["tiny"], "a0")
    scene = view.box_scene({"xi2": [1.0, 1.4], "gamma": [0.1, 1.0]}, {"xi2": 9, "gamma": 7})
    back = Scene.from_text(scene.to_yaml())
    assert back.settings == view.scene.settings and back.needs == view.scene.needs
    assert back.system.name == "stickslip" and back.params == view.scene.params
    xi2, gamma = (a.values for a in back.axes)
    assert np.allclose(xi2, np.linspace(1.0, 1.4, 9))
    assert np.allclose(gamma, np.geomspace(0.1, 1.0, 7))       # the atlas's gamma axis is log-spaced


@pytest.mark.parametrize("box, num, field", [
    ({"xi2": [1.4, 1.0], "gamma": [0.1, 1.0]}, {"xi2": 9, "gamma": 7}, "box.xi2"),
    ({"xi2": [1.0, 1.4], "gamma": [-1.0, 1.0]}, {"xi2": 9, "gamma": 7}, "box.gamma"),
    ({"xi2": [1.0, 1.4]}, {"xi2": 9, "gamma": 7}, "box"),
    ({"xi2": [1.0, 1.4], "gamma": [0.1, 1.0]}, {"xi2": 1, "gamma": 7}, "num.xi2"),
    ({"xi2": [1.0, 1.4], "gamma": [0.1, 1.0]}, {"xi2": 2000, "gamma": 2000}, "num"),
])
def test_a_box_outside_what_a_scene_allows_is_refused_by_field(atlases, box, num, field):
    from stickslip_core.errors import InputError
    view = AtlasView(atlases["tiny"], "a0")
    with pytest.raises(InputError) as exc:
        view.box_scene(box, num)
    assert exc.value.field == field


# -- the workers


def _wait(jobs, job, states, timeout=60):
    t = time.perf_counter()
    while jobs.get(job.id).state not in states:
        assert time.perf_counter() - t < timeout, f"job {job.id} still {job.state}"
        time.sleep(0.05)
    return jobs.get(job.id)


def test_one_job_per_cell_a_second_cell_does_not_wait_and_cancel_ends_the_worker(tmp_path):
    from stickslip_core.explore.jobs import Jobs
    jobs = Jobs(tmp_path / "jobs", workers=2)
    try:
        a = jobs.submit("cell", ("cell", "a0", (1, 2)), sleeper, (60.0,))
        assert jobs.submit("cell", ("cell", "a0", (1, 2)), sleeper, (60.0,)) is a    # the same cell: its job
        b = jobs.submit("cell", ("cell", "a0", (3, 4)), sleeper, (0.2,))
        _wait(jobs, b, ("done",))                    # another cell: done while the first still runs
        assert jobs.get(a.id).state == "running" and jobs.get(b.id).result == {"ok": True, "slept": 0.2}
        assert jobs.cancel(a.id).state == "cancelled"
        assert not a.process.is_alive() and a.process.exitcode is not None     # ended, and reaped
        c = jobs.submit("cell", ("cell", "a0", (1, 2)), sleeper, (0.1,))             # a new job after a cancel
        assert c is not a and _wait(jobs, c, ("done",)).state == "done"
    finally:
        jobs.close()


def test_workers_beyond_the_limit_queue_and_start_in_turn(tmp_path):
    from stickslip_core.explore.jobs import Jobs
    jobs = Jobs(tmp_path / "jobs", workers=1)
    try:
        a = jobs.submit("cell", ("cell", "a0", (0,)), sleeper, (0.5,))
        b = jobs.submit("cell", ("cell", "a0", (1,)), sleeper, (0.1,))
        assert jobs.get(b.id).state == "queued"
        _wait(jobs, b, ("done",))
        assert jobs.get(a.id).ended <= jobs.get(b.id).started
    finally:
        jobs.close()


# -- the server's doors


@pytest.fixture
def server(atlases, tmp_path):
    ex = Explorer([atlases["tiny"], atlases["dry"]], tmp_path / "scenes").start()
    yield ex
    ex.close()


def _request(ex, path, token=True, body=None, headers=None, ctype="application/json"):
    url = f"http://127.0.0.1:{ex.port}{path}"
    if token:
        url += ("&" if "?" in path else "?") + f"token={ex.token}"
    data = None if body is None else (body if isinstance(body, bytes) else json.dumps(body).encode())
    req = urllib.request.Request(url, data=data, method="POST" if data is not None else "GET")
    if data is not None:
        req.add_header("Content-Type", ctype)
    for k, v in (headers or {}).items():
        req.add_header(k, v)
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as err:
        return err.code, err.read()


BOX = {"atlas": "a0", "box": {"xi2": [1.0, 1.4], "gamma": [0.1, 1.0]}, "num": {"xi2": 5, "gamma": 5}}


def _written(ex):
    d = ex.scenes_dir
    return sorted(p.name for p in d.iterdir() if p.name != ".jobs") if d.exists() else []


def test_the_server_listens_on_the_loopback_address_only(server):
    assert server.httpd.server_address[0] == "127.0.0.1"


def test_a_request_without_the_token_or_with_a_wrong_one_is_refused_and_writes_nothing(server):
    for path in ("/", "/static/explore.js", "/api/atlases", "/api/cell?atlas=a0&index=0,0"):
        assert _request(server, path, token=False)[0] == 403
    assert _request(server, "/api/box", token=False, body=BOX)[0] == 403
    assert _request(server, "/api/box?token=" + "x" * len(server.token), token=False, body=BOX)[0] == 403
    assert _written(server) == []
    assert _request(server, "/api/atlases")[0] == 200


def test_a_foreign_origin_is_refused_and_writes_nothing(server):
    for origin in ("http://evil.example", f"http://127.0.0.1:{server.port + 1}", "null"):
        status, _ = _request(server, "/api/box", body=BOX, headers={"Origin": origin})
        assert status == 403
    assert _request(server, "/api/box", body=BOX, headers={"Sec-Fetch-Site": "cross-site"})[0] == 403
    assert _written(server) == []


def test_a_rebinding_host_header_is_refused(server):
    """DNS rebinding: a foreign name resolved to 127.0.0.1 arrives with that name in Host."""
    for host in (f"evil.example:{server.port}", "127.0.0.1", f"127.0.0.1.evil.example:{server.port}"):
        assert _request(server, "/api/atlases", headers={"Host": host})[0] == 403
        assert _request(server, "/api/box", body=BOX, headers={"Host": host})[0] == 403
    assert _written(server) == []


def test_a_post_that_is_not_json_is_refused(server):
    status, _ = _request(server, "/api/box", body=b"atlas=a0", ctype="application/x-www-form-urlencoded")
    assert status == 415 and _written(server) == []


def test_no_client_path_or_name_reaches_the_file_system(server, tmp_path):
    """A client cannot name a file: atlases are keys, scene names are the server's, extra fields are ignored."""
    for key in ("../tiny.nc", str(tmp_path / "x.nc"), "a9", None):
        status, body = _request(server, "/api/box", body={**BOX, "atlas": key})
        assert status == 400 and json.loads(body)["field"] == "atlas"
    status, body = _request(server, "/api/box", body={**BOX, "name": "../../evil", "path": "/tmp/evil.yaml",
                                                      "scene": "../evil"})
    assert status == 200
    out = json.loads(body)
    written = Path(out["scene"])
    assert written.parent == server.scenes_dir and written.name.startswith("tiny_map_box_")
    assert _written(server) == [written.name]
    assert not (tmp_path / "evil.yaml").exists() and not Path("/tmp/evil.yaml").exists()
    for job in ("../../etc/passwd", "0" * 16):
        assert _request(server, f"/api/figure?job={job}&name=poincare_map")[0] == 404
    assert _request(server, "/static/../server.py")[0] == 404


def test_a_box_written_by_the_server_loads_back_as_a_scene(server):
    status, body = _request(server, "/api/box", body=BOX)
    assert status == 200
    out = json.loads(body)
    scene = load_scene(out["scene"])
    assert scene.shape == (5, 5) and out["n_points"] == 25
    assert out["commands"][0].startswith("stickslip sweep ") and out["scene"] in out["commands"][0]


# -- the command line


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "stickslip_core.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def test_point_from_an_atlas_recomputes_the_nearest_cell_bitwise(atlases, tmp_path):
    ds = open_atlas(atlases["tiny"])
    xi2, gamma = float(ds.xi2.values[2]), float(ds.gamma.values[3])
    r = _cli("point", "--from", str(atlases["tiny"]), "--at", f"xi2={xi2 + 0.01},gamma={gamma * 1.02}", "--json",
             "--plot", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "bitwise the stored result" in r.stderr
    out = json.loads(r.stdout)
    assert out["regime"] == str(ds.regime.values[2, 3])
    assert out["params"]["xi2"] == xi2 and out["params"]["gamma"] == gamma
    assert (tmp_path / "poincare_map.png").exists()
    bad = _cli("point", "--from", str(atlases["tiny"]), "--at", "xi2=1", "-p", "gamma=1")
    assert bad.returncode == 2 and "-p" in bad.stderr


def test_render_sel_draws_a_line_of_a_two_parameter_atlas_with_the_value_in_the_title(atlases, tmp_path):
    r = _cli("render", str(atlases["tiny"]), "--sel", "gamma=0.3", "--out", str(tmp_path), "--formats", "svg",
             "--figures", "chaos_map,bifurcation")
    assert r.returncode == 0, r.stderr
    svg = (tmp_path / "bifurcation.svg").read_text()
    assert "gamma = 0.3" in svg
    ds = open_atlas(atlases["tiny"])
    n = int(np.isfinite(ds.poincare.sel(gamma=0.3, method="nearest").values[..., 0]).sum())
    assert f"({n} points)" in svg          # the legend counts the points of that one line
    bad = _cli("render", str(atlases["tiny"]), "--sel", "gamma=0.3,xi2=1", "--out", str(tmp_path))
    assert bad.returncode == 2 and "--sel" in bad.stderr


# -- the page in a real browser


@pytest.fixture(scope="module")
def browser():
    from harness import browser as B
    try:
        driver = B.start()
    except (B.Unavailable, Exception) as exc:      # noqa: BLE001 -- said below, and a failure under CI
        if CI:
            pytest.fail(f"the browser test must run in CI: {exc}")
        pytest.skip(f"no headless Chromium here: {exc}")
    yield driver, B
    driver.quit()


def _shot(driver, name, tmp_path):
    """A screenshot of the page's state, checked to show something (not one flat colour)."""
    from PIL import Image
    out = Path(os.environ.get("STICKSLIP_SCREENSHOTS", tmp_path)) / f"explore_{name}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    driver.save_screenshot(str(out))
    img = np.asarray(Image.open(out).convert("RGB"), float)
    assert img.std() > 10 and len(np.unique(img.reshape(-1, 3)[::97], axis=0)) > 20, f"{out} looks blank"
    return out


def _open(driver, ex, timeout=30):
    from selenium.webdriver.support.ui import WebDriverWait
    t = time.perf_counter()
    driver.get(ex.url)
    WebDriverWait(driver, timeout).until(lambda d: d.execute_script("return document.body.dataset.ready === '1'"))
    return time.perf_counter() - t


def _cell_point(driver, key, index, shape):
    """Offsets from the centre of atlas ``key``'s map to the centre of cell ``index``."""
    from selenium.webdriver.common.by import By
    ov = driver.find_element(By.CSS_SELECTOR, f'.panel[data-key="{key}"] canvas.overlay')
    left, top, right, bottom = 58, 8, 8, 38
    w = ov.size["width"] - left - right
    h = ov.size["height"] - top - bottom
    x = left + (index[0] + 0.5) / shape[0] * w
    y = top + h - (index[1] + 0.5) / shape[1] * h
    return ov, x - ov.size["width"] / 2, y - ov.size["height"] / 2


def test_the_page_hovers_clicks_recomputes_and_writes_a_box_in_a_real_browser(browser, atlases, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    driver, B = browser
    ex = Explorer([atlases["tiny"], atlases["dry"]], tmp_path / "scenes").start()
    try:
        _open(driver, ex)
        assert B.console_errors(driver) == []
        keys = [p.get_attribute("data-key") for p in driver.find_elements(By.CSS_SELECTOR, ".panel[data-key]")]
        assert keys == ["a0", "a1", "a0-a1"]          # both atlases and the map of where they differ
        _shot(driver, "loaded", tmp_path)

        ds = open_atlas(atlases["tiny"])
        i, j = 2, 3
        ov, dx, dy = _cell_point(driver, "a0", (i, j), (5, 5))
        ActionChains(driver).move_to_element_with_offset(ov, dx, dy).perform()
        tip = WebDriverWait(driver, 5).until(lambda d: d.find_element(By.ID, "tooltip").text)
        assert f"regime {ds.regime.values[i, j]}" in tip
        assert f"xi2 = {float(ds.xi2.values[i]):.6g}" in tip and f"gamma = {float(ds.gamma.values[j]):.6g}" in tip
        lam, se = float(ds.lambda_max.values[i, j]), float(ds.lambda_max_stderr.values[i, j])
        shown = float(tip.split("\u03bb\u2081 = ")[1].split()[0])
        assert abs(shown - lam) <= max(se, 1e-3 * abs(lam), 1e-12)
        for key in ("a1", "a0-a1"):        # the cursor linked on the other atlas and the difference map
            assert driver.find_element(By.CSS_SELECTOR, f'.panel[data-key="{key}"]').get_attribute(
                "data-cursor") == f"{i},{j}"
        _shot(driver, "hover", tmp_path)

        ActionChains(driver).move_to_element_with_offset(ov, dx, dy).click().perform()
        stored = WebDriverWait(driver, 10).until(lambda d: d.find_element(By.ID, "stored").text)
        assert str(ds.regime.values[i, j]) in stored
        WebDriverWait(driver, 120).until(lambda d: "recomputed:" in d.find_element(By.ID, "recompute-status").text)
        assert "bitwise the stored result" in driver.find_element(By.ID, "recompute-status").text
        WebDriverWait(driver, 20).until(lambda d: all(
            d.execute_script("return arguments[0].complete && arguments[0].naturalWidth > 0", im)
            for im in d.find_elements(By.CSS_SELECTOR, "#figures img")))
        assert len(driver.find_elements(By.CSS_SELECTOR, "#figures img")) >= 3
        _shot(driver, "recomputed", tmp_path)

        a = _cell_point(driver, "a0", (1, 1), (5, 5))
        b = _cell_point(driver, "a0", (3, 3), (5, 5))
        ActionChains(driver).move_to_element_with_offset(a[0], a[1], a[2]).click_and_hold() \
            .move_to_element_with_offset(b[0], b[1], b[2]).release().perform()
        WebDriverWait(driver, 5).until(lambda d: d.find_element(By.ID, "box-write"))
        driver.find_element(By.ID, "box-write").click()
        cmds = WebDriverWait(driver, 20).until(lambda d: d.find_element(By.ID, "box-commands").text)
        path = Path(cmds.split()[2])
        scene = load_scene(path)
        assert path.parent == ex.scenes_dir
        lo, hi = scene.axes[0].values[[0, -1]]
        assert (lo, hi) == (float(ds.xi2.values[1]), float(ds.xi2.values[3]))
        _shot(driver, "box", tmp_path)
        assert B.console_errors(driver) == []
    finally:
        ex.close()


def test_a_box_computed_from_the_page_joins_it_as_a_new_atlas(browser, atlases, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    driver, B = browser
    ex = Explorer([atlases["tiny"]], tmp_path / "scenes").start()
    try:
        _open(driver, ex)
        a = _cell_point(driver, "a0", (3, 0), (5, 5))
        b = _cell_point(driver, "a0", (4, 1), (5, 5))
        ActionChains(driver).move_to_element_with_offset(a[0], a[1], a[2]).click_and_hold() \
            .move_to_element_with_offset(b[0], b[1], b[2]).release().perform()
        for el in driver.find_elements(By.CSS_SELECTOR, "#box-form input[data-dim]"):
            el.clear()
            el.send_keys("2")
        driver.find_element(By.ID, "box-run").click()
        driver.find_element(By.ID, "box-write").click()
        WebDriverWait(driver, 300).until(lambda d: len(d.find_elements(By.CSS_SELECTOR, '.panel[data-key="a1"]')))
        WebDriverWait(driver, 30).until(lambda d: d.execute_script("return document.body.dataset.ready === '1'"))
        atlas = next(ex.scenes_dir.glob("*.nc"))
        assert open_atlas(atlas).sizes["xi2"] == 2 and B.console_errors(driver) == []
        _shot(driver, "box_computed", tmp_path)
    finally:
        ex.close()


def test_a_201_by_201_atlas_opens_in_the_browser_in_under_5_s(browser, tmp_path):
    driver, B = browser
    big = synthetic.synthetic_map(tmp_path / "big.nc", 201)
    ex = Explorer([big], tmp_path / "scenes").start()
    try:
        seconds = _open(driver, ex)
        assert B.console_errors(driver) == []
        _shot(driver, "big", tmp_path)
        print(f"201 x 201 atlas: page ready in {seconds:.2f} s")
        assert seconds < 5.0
    finally:
        ex.close()


def test_a_continued_branch_is_drawn_over_the_bifurcation_diagram_in_the_browser(browser, bautin, tmp_path):
    driver, B = browser
    atlas, branch = bautin
    ex = Explorer([atlas], tmp_path / "scenes", branches=[branch]).start()
    try:
        _open(driver, ex)
        assert B.console_errors(driver) == []
        assert driver.execute_script("return panels[0].curves.length") == 1
        _shot(driver, "branches", tmp_path)
    finally:
        ex.close()
