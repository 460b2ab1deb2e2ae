import numpy as np
import pytest

from planners import (
    BlockedCellError,
    Georef,
    Grid,
    MapFormatError,
    OutOfGridError,
    read_map,
    write_map,
)


def test_ascii_puts_north_at_the_top():
    grid = Grid.from_ascii(
        """
        #..
        ...
        """.replace(" ", "")
    )
    assert (grid.width, grid.height) == (3, 2)
    assert grid.blocked[1, 0]  # the top-left character is the north-west cell (0, 1)
    assert grid.is_free((0, 0))
    assert not grid.is_free((0, 1))


def test_grid_is_frozen_and_owns_its_arrays():
    occupied = np.zeros((2, 2), dtype=bool)
    grid = Grid.from_occupancy(occupied)
    occupied[0, 0] = True
    assert grid.is_free((0, 0)), "the grid must copy its input"
    with pytest.raises(ValueError, match="read-only"):
        grid.occupied[0, 0] = True
    with pytest.raises(AttributeError):
        grid.cost = None  # type: ignore[misc]


def test_cost_inf_blocks_and_below_one_is_refused():
    cost = np.array([[1.0, np.inf], [2.5, 1.0]])
    grid = Grid.from_occupancy(np.zeros((2, 2)), cost=cost)
    assert not grid.is_free((1, 0))
    assert grid.cell_cost((0, 1)) == 2.5
    assert not grid.uniform
    with pytest.raises(ValueError, match=">= 1"):
        Grid.from_occupancy(np.zeros((2, 2)), cost=np.full((2, 2), 0.5))
    with pytest.raises(ValueError, match="differs"):
        Grid.from_occupancy(np.zeros((2, 2)), cost=np.ones((3, 2)))


def test_endpoint_errors_name_the_cell():
    grid = Grid.from_ascii("..\n#.\n")
    with pytest.raises(OutOfGridError, match=r"goal 5,0 is outside the 2 x 2 grid"):
        grid.check_endpoint("goal", (5, 0))
    with pytest.raises(BlockedCellError, match="start 0,0"):
        grid.check_endpoint("start", (0, 0))


def test_with_blocked_leaves_the_original_alone():
    grid = Grid.from_ascii("...\n")
    walled = grid.with_blocked([(1, 0), (9, 9)])
    assert grid.is_free((1, 0))
    assert not walled.is_free((1, 0))


def test_georef_refuses_impossible_values():
    with pytest.raises(ValueError, match="latitude"):
        Georef(origin_lat_deg=91.0)
    with pytest.raises(ValueError, match="cell size"):
        Georef(cell_size_m=0.0)


@pytest.mark.parametrize("suffix", [".map", ".txt", ".npy"])
def test_map_files_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(3)
    grid = Grid.from_occupancy(rng.random((7, 11)) < 0.3)
    path = tmp_path / f"m{suffix}"
    write_map(grid, path)
    again = read_map(path)
    assert np.array_equal(again.blocked, grid.blocked)


def test_weighted_npy_round_trips(tmp_path):
    cost = np.array([[1.0, 3.0], [np.inf, 1.5]])
    grid = Grid.from_occupancy(np.zeros((2, 2)), cost=cost)
    write_map(grid, tmp_path / "w.npy")
    again = read_map(tmp_path / "w.npy")
    assert np.array_equal(again.cost, cost)


def test_movingai_map_reads_terrain_letters_and_crlf():
    text = "type octile\r\nheight 2\r\nwidth 4\r\nmap\r\n.GST\r\n@OW.\r\n"
    grid = Grid.from_ascii("....\n....\n")  # same shape, for comparison
    from planners._mapfiles import parse_movingai

    m = parse_movingai(text)
    assert (m.width, m.height) == (grid.width, grid.height)
    assert m.blocked[1].tolist() == [False, False, False, True]  # north row: . G S T
    assert m.blocked[0].tolist() == [True, True, True, False]


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("type octile\nheight 2\nwidth 2\nmap\n..\n", "expected 2 rows"),
        ("type octile\nheight 1\nwidth 3\nmap\n..\n", "row has 2 cells"),
        ("type octile\nheight 1\nwidth 2\nmap\n.x\n", "unknown terrain"),
        ("type hex\nheight 1\nwidth 1\nmap\n.\n", "type octile"),
        ("height 1\nwidth 1\n", "no 'map' line"),
        ("type octile\nheight 100000\nwidth 100000\nmap\n", "exceeds"),
    ],
)
def test_bad_movingai_maps_say_why(tmp_path, text, reason):
    path = tmp_path / "bad.map"
    path.write_text(text)
    with pytest.raises(MapFormatError, match=reason):
        read_map(path)


def test_missing_and_binary_files_are_map_errors(tmp_path):
    with pytest.raises(MapFormatError, match="no such file"):
        read_map(tmp_path / "nope.map")
    (tmp_path / "bin.txt").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(MapFormatError):
        read_map(tmp_path / "bin.txt")


def test_one_cell_map():
    grid = Grid.from_ascii(".\n")
    assert (grid.width, grid.height, grid.free_cells()) == (1, 1, 1)
