"""Tests of the Python module liftopt against the command line it mirrors.

Run by ctest (tests/python/CMakeLists.txt) with Debian's /usr/bin/python3, PYTHONPATH=build/python and
LIFTOPT_BINARY / LIFTOPT_SOURCE_DIR in the environment:
    python3 test_module.py Module      # milliseconds: geometry, archives, errors (no DEM time)
    python3 test_module.py Evaluate    # seconds: short DEM runs, each beside the same run of the CLI
Plain unittest: Debian's python3 has no pytest by default.
"""
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import liftopt

BINARY = os.environ["LIFTOPT_BINARY"]
SOURCE = os.environ["LIFTOPT_SOURCE_DIR"]
TEHRAN = os.path.join(SOURCE, "configs", "tehran_lab_mill.toml")
HILO = os.path.join(SOURCE, "configs", "hilo_lab_mill.toml")

# The short mill the CLI tests run (tests/app/cli_test.cpp kTinyRun): 40 small balls in a 40 mm slice, no
# lifters, half a revolution of spin-up and one measured, one thread (so a seed gives one result).
TINY = {
    "media.big.count": 0,
    "media.small.count": 40,
    "mill.length_m": 0.04,
    "lifters.count": 0,
    "run.measured_revolutions": 1,
    "run.spinup_revolutions": 0.5,
    "run.threads": 1,
}

# What differs between two runs of one design: the wall clock.
WALL_CLOCK_KEYS = {"wall_seconds", "particle_steps_per_second", "measured_wall_seconds",
                   "measured_particle_steps_per_second"}


def cli(*args, check=True):
    r = subprocess.run([BINARY, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"liftopt {' '.join(args)} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
    return r


def set_args(overrides):
    """The --set texts of typed overrides (Python True is TOML true)."""
    args = []
    for k, v in overrides.items():
        text = ("true" if v else "false") if isinstance(v, bool) else str(v)
        args += ["--set", f"{k}={text}"]
    return args


def assert_printed(test, printed, value, what):
    """`value` is what liftopt geometry printed as `printed` (4 significant digits, core::format_number)."""
    shown = float(printed)
    if shown == 0:
        test.assertLess(abs(value), 5e-4, what)
        return
    half_digit = 0.5 * 10 ** (math.floor(math.log10(abs(shown))) - 3)
    test.assertLessEqual(abs(value - shown), half_digit * 1.000001, f"{what}: {value} printed as {printed}")


def parse_geometry(text):
    """liftopt geometry's figure lines ("  LABEL  VALUE  UNIT", a row's indented under "  row NAME (N lifters)"):
    {(row or None, label): value text}, and the mill line's diameter and length."""
    figures, row = {}, None
    for line in text.splitlines():
        m = re.match(r"^  row (\S+) \(\d+ lifters\)$", line)
        if m:
            row = m.group(1)
            continue
        m = re.match(r"^  ( *)(\S.*?) {2,}(\S+) +\S", line)
        if not m:
            continue
        if not m.group(1):
            row = None  # the liner's figures after the rows are not indented
        figures[(row, m.group(2))] = m.group(3)
    mill = re.search(r"inner diameter (\S+) mm, length (\S+) mm", text)
    return figures, mill.group(1), mill.group(2)


class Module(unittest.TestCase):
    def test_version_is_the_binarys(self):
        printed = cli("--version").stdout.strip()
        self.assertTrue(printed.startswith("liftopt " + liftopt.__version__ + " "), printed)
        self.assertTrue(liftopt.version().startswith(liftopt.__version__ + "+"), liftopt.version())
        self.assertIn(liftopt.version().split("+")[1].split(".")[0], printed)

    def test_functions_take_keywords_and_have_docstrings(self):
        for f in (liftopt.evaluate, liftopt.geometry, liftopt.load_archive, liftopt.archive_info, liftopt.version):
            self.assertGreater(len(f.__doc__ or ""), 40, f.__name__)
        self.assertIn("overrides", liftopt.evaluate.__doc__)
        g = liftopt.geometry(config_path=TEHRAN, overrides={"lifters.count": 6})
        self.assertEqual(g["lifter_count"], 6)
        self.assertEqual(liftopt.geometry(pathlib.Path(TEHRAN))["config"], TEHRAN)  # a pathlib.Path is a path too

    def test_geometry_matches_what_the_cli_prints(self):
        keys = {
            "lifter height": "lifter_height_mm", "lifter base width": "lifter_base_width_mm",
            "cross-section of one lifter (profile)": "profile_area_mm2", "of which above the shell": "exposed_area_mm2",
            "lifter area ratio (seed 002)": "lifter_area_ratio_percent",
            "leading face angle (from radial)": "leading_face_angle_deg",
            "trailing face angle (from radial)": "trailing_face_angle_deg",
            "bare shell between lifters (arc)": "gap_at_shell_mm", "as a chord": "gap_chord_at_shell_mm",
            "mass of one lifter": "mass_per_lifter_kg", "mass of all lifters": "total_lifter_mass_kg",
            "lifter mass per metre of mill": "lifter_mass_per_length_kg_m", "open cross-section": "open_area_mm2",
            "open volume": "open_volume_litre",
        }
        overrides = {"lifters.count": 8, "lifters.profile": "trapezoidal", "lifters.face_angle_deg": 20,
                     "lifters.height_m": 0.012, "lifters.width_m": 0.03}
        g = liftopt.geometry(TEHRAN, overrides)
        figures, diameter, length = parse_geometry(cli("geometry", TEHRAN, *set_args(overrides)).stdout)
        self.assertTrue(g["valid"])
        self.assertEqual(g["findings"], [])
        self.assertEqual(g["lifter_count"], 8)
        self.assertEqual(g["lifter_rows"][0]["profile"], "trapezoidal")
        assert_printed(self, diameter, g["mill_diameter_mm"], "diameter")
        assert_printed(self, length, g["mill_length_mm"], "length")
        self.assertEqual(set(label for _, label in figures), set(keys), figures)
        for (_, label), printed in figures.items():
            assert_printed(self, printed, g[keys[label]], label)
        self.assertGreater(g["leading_face_angle_deg"], 1)  # a trapezoid's face leans: not a trivial zero

    def test_geometry_of_lifter_rows_matches_what_the_cli_prints(self):
        row_keys = {
            "lifter height": "lifter_height_mm", "lifter base width": "lifter_base_width_mm",
            "cross-section of one (profile)": "profile_area_mm2", "of which above the shell": "exposed_area_mm2",
            "leading face angle (from radial)": "leading_face_angle_deg",
            "trailing face angle (from radial)": "trailing_face_angle_deg", "mass of one lifter": "mass_per_lifter_kg",
        }
        liner_keys = {
            "lifter area ratio (seed 002)": "lifter_area_ratio_percent",
            "narrowest bare shell (high-low)": "gap_at_shell_mm", "as a chord": "gap_chord_at_shell_mm",
            "mass of all lifters": "total_lifter_mass_kg", "lifter mass per metre of mill": "lifter_mass_per_length_kg_m",
            "open cross-section": "open_area_mm2", "open volume": "open_volume_litre",
        }
        g = liftopt.geometry(HILO)
        figures, _, _ = parse_geometry(cli("geometry", HILO).stdout)
        rows = {r["name"]: r for r in g["lifter_rows"]}
        self.assertEqual(sorted(rows), ["high", "low"])
        self.assertEqual(g["gap_between_rows"], ["high", "low"])
        self.assertIsNone(g["lifter_height_mm"])  # each row has its own, as geometry prints them
        checked = 0
        for (row, label), printed in figures.items():
            if row is None:
                assert_printed(self, printed, g[liner_keys[label]], label)
            else:
                assert_printed(self, printed, rows[row][row_keys[label]], f"row {row}: {label}")
            checked += 1
        self.assertEqual(checked, 2 * len(row_keys) + len(liner_keys))

    def test_an_invalid_layout_is_reported_not_raised(self):
        overrides = {"lifters.count": 40, "lifters.width_m": 0.03}
        g = liftopt.geometry(TEHRAN, overrides)
        self.assertEqual(cli("geometry", TEHRAN, *set_args(overrides), check=False).returncode, 2)
        self.assertFalse(g["valid"])
        self.assertIn("lifters_overlap", [f["rule"] for f in g["findings"] if f["severity"] == "error"])
        self.assertIsNone(g["open_area_mm2"])

    def test_an_unknown_key_is_an_input_error_naming_it(self):
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.evaluate(TEHRAN, overrides={"lifters.heigth_m": 0.01})
        self.assertIsInstance(c.exception, ValueError)
        self.assertIn("lifters.heigth_m", str(c.exception))
        self.assertIn("unknown key", str(c.exception))
        self.assertEqual(len(c.exception.problems), 1)

    def test_a_bad_value_is_an_input_error_naming_key_value_and_what_is_allowed(self):
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.evaluate(TEHRAN, overrides={"mill.speed_rpm": -5})
        text = str(c.exception)
        self.assertIn("mill.speed_rpm", text)
        self.assertIn("-5", text)
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.geometry(TEHRAN, overrides={"lifters.count": "eight"})
        self.assertIn("lifters.count", str(c.exception))
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.geometry(TEHRAN, overrides={"lifters.count": None})
        self.assertIn("overrides lifters.count", str(c.exception))
        self.assertIn("NoneType", str(c.exception))
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.geometry(TEHRAN, overrides={"lifters.count": 2 ** 70})
        self.assertIn("64-bit", str(c.exception))

    def test_seed_beside_an_override_of_the_seed_is_refused(self):
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.evaluate(TEHRAN, overrides={"run.seed": 3}, seed=4)
        self.assertIn("run.seed", str(c.exception))

    def test_a_missing_config_or_archive_is_an_input_error_naming_the_file(self):
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.geometry("no/such/mill.toml")
        self.assertIn("no/such/mill.toml", str(c.exception))
        with self.assertRaises(liftopt.InputError) as c:
            liftopt.load_archive("no/such/search.db")
        self.assertIn("no/such/search.db", str(c.exception))

    def test_load_archive_has_one_row_per_evaluation_of_a_search(self):
        with tempfile.TemporaryDirectory() as d:
            db = os.path.join(d, "zdt1.db")
            csv = os.path.join(d, "pareto.csv")
            cli("optimize", "--problem", "zdt1", "--budget", "8", "--archive", db)
            cli("pareto", db, "--plot", "", "--csv", csv)
            rows = liftopt.load_archive(db)
            info = liftopt.archive_info(db)
            with open(csv) as f:
                table = [line.rstrip("\n").split(",") for line in f]
        self.assertEqual(len(rows), 8)
        columns = ["id", "status", "x1", "x2", "x3", "x4", "x5", "x6", "f1", "f1_stderr", "f2", "f2_stderr",
                   "wall_s", "seed", "version", "error"]
        for r in rows:
            self.assertEqual(list(r), columns)
            self.assertEqual(r["status"], "ok")
            self.assertIsNone(r["error"])
            self.assertEqual(r["version"], liftopt.version())
            self.assertAlmostEqual(r["f1"], r["x1"], places=12)  # ZDT1: f1 = x1
        self.assertEqual(sorted(r["id"] for r in rows), list(range(1, 9)))
        # the same numbers as optimize's own CSV (full precision there)
        header = table[0]
        for line, r in zip(table[1:], rows):
            self.assertEqual(int(line[header.index("id")]), r["id"])
            for k in ("x1", "f1", "f2"):
                self.assertEqual(float(line[header.index(k)]), r[k], k)
        self.assertEqual(info["variables"], ["x1", "x2", "x3", "x4", "x5", "x6"])
        self.assertEqual([o["name"] for o in info["objectives"]], ["f1", "f2"])
        self.assertEqual(info["identity"]["evaluator.problem"], "zdt1")
        self.assertEqual((info["evaluations"], info["ok"]), (8, 8))
        self.assertEqual(len(info["reference_point"]), 2)

    def test_load_archive_makes_a_data_frame(self):
        try:
            import pandas
        except ImportError:
            self.skipTest("pandas is not installed for " + sys.executable)
        with tempfile.TemporaryDirectory() as d:
            db = os.path.join(d, "zdt1.db")
            cli("optimize", "--problem", "zdt1", "--budget", "8", "--archive", db)
            frame = pandas.DataFrame(liftopt.load_archive(db))
        self.assertEqual(frame.shape[0], 8)
        self.assertEqual(str(frame["f1"].dtype), "float64")


class Evaluate(unittest.TestCase):
    def test_the_same_dict_as_the_clis_json_for_the_same_seed(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "e.json")
            cli("evaluate", TEHRAN, *set_args(TINY), "--set", "run.seed=7", "--quiet", "--json", path)
            with open(path) as f:
                expected = json.load(f)
        got = liftopt.evaluate(TEHRAN, overrides=TINY, seed=7)
        self.assertIsInstance(got["net_power_W"], float)
        self.assertGreater(got["net_power_W"], 0)
        self.assertEqual(got["net_power_W"], expected["net_power_W"])
        self.assertEqual(got["seed"], 7)
        self.assertEqual(list(got), list(expected))  # the same keys, in the same order
        for k in WALL_CLOCK_KEYS:
            del got[k], expected[k]
        self.assertEqual(got, expected)
        # another seed is another run (so the equality above is not of a figure that ignores the seed)
        other = liftopt.evaluate(TEHRAN, overrides=TINY, seed=8)
        self.assertNotEqual(other["net_power_W"], expected["net_power_W"])

    def test_the_gil_is_released_during_the_run(self):
        done = threading.Event()
        result = {}

        def run():
            result["d"] = liftopt.evaluate(TEHRAN, overrides=TINY, seed=3)
            done.set()

        worker = threading.Thread(target=run)
        ticks = 0
        start = time.monotonic()
        worker.start()
        while not done.is_set():
            ticks += 1
            time.sleep(0.01)
        worker.join()
        wall = time.monotonic() - start
        # a run holding the GIL would leave this thread a tick or two; released, it ticks throughout
        self.assertGreater(wall, 0.2, "the run was too short to tell")
        self.assertGreater(ticks, 0.5 * wall / 0.01, f"{ticks} ticks in {wall:.2f} s")
        self.assertGreater(result["d"]["net_power_W"], 0)

    def test_an_energy_mismatch_is_a_run_error_holding_the_figures(self):
        # as cli_test.cpp's EnergyMismatch: a step this long loses energy in the contacts (exit 3 on the CLI)
        overrides = dict(TINY, **{"run.timestep_s": 3.6e-5})
        with self.assertRaises(liftopt.RunError) as c:
            liftopt.evaluate(TEHRAN, overrides=overrides)
        self.assertIsInstance(c.exception, RuntimeError)
        self.assertIn("energy balance", str(c.exception))
        self.assertIs(c.exception.result["energy_balance"]["ok"], False)
        allowed = liftopt.evaluate(TEHRAN, overrides=dict(overrides, **{"run.allow_energy_mismatch": True}))
        self.assertIs(allowed["energy_balance"]["ok"], False)

    def test_load_archive_of_a_sweep_has_its_swept_keys_and_figures(self):
        with tempfile.TemporaryDirectory() as d:
            db = os.path.join(d, "sweep.db")
            base = dict(TINY)
            del base["lifters.count"]
            cli("sweep", TEHRAN, *set_args(base), "--grid", "lifters.count=0,4", "--archive", db, "--csv", "")
            rows = liftopt.load_archive(db)
        self.assertEqual(sorted(r["lifters.count"] for r in rows), [0, 4])
        for r in rows:
            self.assertEqual(r["status"], "ok")
            self.assertNotIn("design_hash", r)  # the archive's key, no design value
            self.assertGreater(r["net_power_W"], 0)
            self.assertIn("net_power_stderr_W", r)
            self.assertGreater(r["wall_s"], 0)


class Search(unittest.TestCase):
    """ask() / tell() from Python on the archive `liftopt ask` / `liftopt tell` use (no DEM time: the results are
    written by hand, as a user's own simulator would)."""

    def test_ask_and_tell_share_the_archive_with_the_cli(self):
        with tempfile.TemporaryDirectory() as d:
            db = os.path.join(d, "lab.search.db")
            s = liftopt.Search(db, config=TEHRAN, overrides={"search.budget": 3}, seed=5)
            self.assertEqual([o["name"] for o in s.objectives],
                             ["net_power", "kinetic_energy", "milling_rate", "cataracting_fraction"])
            self.assertIn("lifters.count", s.variables)
            first = s.ask(count=2)
            self.assertEqual(len(first), 2)
            self.assertNotEqual(first[0]["design"], first[1]["design"])
            self.assertNotEqual(first[0]["id"], first[1]["id"])
            for r in first:
                self.assertEqual(len(r["set"]), len(r["design"]))
                self.assertEqual(r["resolved_config"]["run"]["seed"], r["seed"])
            self.assertEqual(sorted(x["id"] for x in s.reservations()), sorted(r["id"] for r in first))
            result = {"objectives": {"net_power": {"mean": 12.5, "stderr": 0.25}, "kinetic_energy": 1.5,
                                     "milling_rate": 1e-4, "cataracting_fraction": 0.08}}
            told = s.tell(first[0]["id"], result)
            self.assertEqual(told["status"], "ok")
            self.assertEqual((told["finished"], told["reserved"]), (1, 1))
            with self.assertRaises(liftopt.InputError) as c:
                s.tell(first[0]["id"], result)
            self.assertIn("told already", str(c.exception))
            with self.assertRaises(liftopt.InputError) as c:
                s.tell(first[1]["id"], {"objectives": {"net_power": 1.0}})
            self.assertIn("objectives.kinetic_energy: missing", str(c.exception))
            self.assertEqual(s.tell(first[1]["id"], {"error": "my solver diverged"})["status"], "failed")
            # the CLI continues the same search from the archive alone: the third design of the budget, another seed
            line = cli("ask", db).stdout.strip()
            third = json.loads(line)
            self.assertNotIn(third["design"], [r["design"] for r in first])
            self.assertNotIn(third["seed"], [r["seed"] for r in first])
            # and Python, reopening the archive without its config, sees the CLI's reservation; the budget is spent
            again = liftopt.Search(db)
            self.assertEqual(again.seed, 5)
            self.assertEqual([x["id"] for x in again.reservations()], [third["id"]])
            self.assertEqual(again.ask(), [])
            rows = liftopt.load_archive(db)
            self.assertEqual([r["status"] for r in rows], ["ok", "failed"])
            self.assertEqual(rows[0]["net_power_W"], 12.5)
            self.assertEqual(rows[0]["kinetic_energy_J"], 1.5)
            self.assertIsNone(rows[0]["kinetic_energy_stderr_J"])

    def test_a_changed_config_is_refused_naming_the_difference(self):
        with tempfile.TemporaryDirectory() as d:
            db = os.path.join(d, "s.db")
            liftopt.Search(db, config=TEHRAN, seed=1).ask()
            with self.assertRaises(liftopt.InputError) as c:
                liftopt.Search(db, config=TEHRAN, overrides={"mill.speed_rpm": 65}).ask()
            self.assertIn("config.mill.speed_rpm", str(c.exception))


if __name__ == "__main__":
    unittest.main()
