"""``facer plane``: the grid, the composed sheet (labels, markers), and a real offscreen sheet."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from facer.cli import main
from facer.cli.plane import BG, MARK, compose_sheet, grid_points
from facer.errors import FormatError, ShapeError


def test_grid_points_order():
    g = grid_points(3)
    assert g.shape == (9, 2)
    np.testing.assert_array_equal(g[0], [-1, 1])    # top left: sad, excited
    np.testing.assert_array_equal(g[2], [1, 1])     # top right: happy, excited
    np.testing.assert_array_equal(g[4], [0, 0])     # centre: neutral
    np.testing.assert_array_equal(g[8], [1, -1])    # bottom right: happy, relaxed
    with pytest.raises(FormatError, match=">= 2"):
        grid_points(1)


def _tiles(grid: int, s: int) -> np.ndarray:
    colours = np.linspace(60, 200, grid * grid).astype(np.uint8)
    tiles = np.zeros((grid * grid, s, s, 3), np.uint8)
    tiles[..., 1] = colours[:, None, None]
    return tiles


def test_compose_sheet_places_tiles_labels_and_markers():
    grid, s = 3, 96
    markers = {"centre": (0.0, 0.0), "corner": (1.0, 1.0)}
    sheet = compose_sheet(_tiles(grid, s), grid, markers, title="a title")
    h, w, _ = sheet.shape
    assert sheet.dtype == np.uint8 and h > grid * s and w > grid * s
    # find the tiles: columns/rows whose green channel is a tile colour
    tile_mask = (sheet[..., 0] == 0) & (sheet[..., 2] == 0) & (sheet[..., 1] >= 60)
    ys, xs = np.nonzero(tile_mask)
    top, left = ys.min(), xs.min()
    pitch = (xs.max() - left + 1 - s) // (grid - 1)
    # tile k sits at row k // grid, column k % grid (its colour checked inside, away from text)
    colours = np.linspace(60, 200, grid * grid).astype(np.uint8)
    for k in range(grid * grid):
        r, c = divmod(k, grid)
        y, x = top + r * pitch + s // 3, left + c * pitch + s - 8
        assert sheet[y, x, 1] == colours[k], (k, sheet[y, x])
    # the markers are rings in the marker colour around the cell centres of their points
    for r, c in ((1, 1), (0, 2)):
        cy, cx = top + r * pitch + s // 2, left + c * pitch + s // 2
        patch = sheet[cy - 8:cy + 9, cx - 8:cx + 9].reshape(-1, 3)
        assert (np.abs(patch.astype(int) - MARK).sum(axis=1) < 40).any()
    # labels: ink in the margins (left: arousal, bottom: valence, top: title)
    ink = np.abs(sheet.astype(int) - BG).sum(axis=2) > 60
    assert ink[:, :left - 12].any() and ink[ys.max() + 4:, :].any() and ink[:top - 4, :].any()


def test_compose_sheet_refuses_wrong_tiles():
    with pytest.raises(ShapeError, match="expected"):
        compose_sheet(np.zeros((4, 32, 32, 3), np.uint8), 3, {})
    with pytest.raises(ShapeError):
        compose_sheet(np.zeros((9, 32, 32, 3), np.float32), 3, {})


@pytest.mark.render
def test_plane_renders_a_sheet(tmp_path, rig_face, capsys):
    out = tmp_path / "plane.png"
    code = main(["plane", "-o", str(out), "--grid", "3", "--size", "48", "--aa", "none"])
    assert code == 0
    cap = capsys.readouterr()
    assert cap.out.strip() == str(out)
    assert "rendering 9/9 faces" in cap.err  # progress on stderr
    sheet = np.asarray(Image.open(out).convert("RGB"))
    assert sheet.shape[0] > 3 * 48 and sheet.shape[1] > 3 * 48
    assert [p.name for p in tmp_path.iterdir()] == ["plane.png"]  # written atomically


@pytest.mark.render
def test_plane_tiles_show_the_blend(rig_face):
    from facer.cli.plane import render_plane

    with pytest.warns(UserWarning, match="no entries for"):  # the rig has a few AUs only
        sheet, tiles, plane = render_plane(rig_face, grid=3, size=48, aa="none",
                                           method="barycentric")
    assert tiles.shape == (9, 48, 48, 3) and plane.method == "barycentric"
    # the happy-excited corner smiles (the rig's smile targets move), sad-relaxed does not
    # move them: those tiles differ, and the centre (neutral) equals the rest-pose render
    assert not np.array_equal(tiles[2], tiles[6])
    from facer.render.scene import Scene

    with Scene(rig_face, size=(48, 48), aa="none") as scene:
        rest = scene.render(rig_face.evaluate(rig_face.dofs.defaults[None]))
    np.testing.assert_array_equal(tiles[4], rest)


@pytest.mark.render
def test_plane_uses_the_chosen_preset_folder(tmp_path, rig_face, capsys):
    folder = tmp_path / "mine"
    assert main(["preset", "new", "grin", "--aus", "12E", "--at", "0.9,0.1",
                 "--dir", str(folder)]) == 0
    out = tmp_path / "p.png"
    assert main(["plane", "-o", str(out), "--grid", "2", "--size", "32", "--aa", "none",
                 "--dir", str(folder), "-q"]) == 0
    assert out.exists()


@pytest.mark.parametrize("argv, fragment", [
    (["--grid", "1"], "--grid: expected an integer >= 2"),
    (["--method", "rbf"], "unknown blend method 'rbf'"),
    (["--camera", "above"], "camera"),
    (["--size", "4"], "--size"),
])
def test_bad_arguments_fail_clearly_and_write_nothing(tmp_path, rig_face, capsys, argv,
                                                      fragment):
    out = tmp_path / "x.png"
    assert main(["plane", "-o", str(out), "-q", *argv]) == 2
    assert fragment in capsys.readouterr().err
    assert not out.exists()


def test_the_sheet_names_the_identity_it_shows():
    from facer.cli.plane import face_title
    from facer.face import builtin_face

    assert face_title(builtin_face(2000)) == "builtin"
    assert face_title(builtin_face(2000, identity="young_woman")) == "young_woman"
    assert face_title(builtin_face(2000, identity="age=60,sex=1")) == "sex=1,age=60"
