// The [ore] table's checks (file:line, exit 2, before any DEM time) and the grind command, run as a user would.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/text.hpp"
#include "run_liftopt.hpp"

namespace fs = std::filesystem;

namespace {

fs::path dir() {
  const fs::path d = fs::temp_directory_path() / ("liftopt_grinding_cli_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string write(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  std::ofstream(p) << text;
  return p.string();
}

// A small mill (0.25 m, 4 lifters, 60 balls of 10 mm) measured for a twentieth of a revolution, then `ore`.
std::string config(const std::string& ore) {
  return "[mill]\ndiameter_m = 0.25\nlength_m = 0.1\nspeed_fraction_critical = 0.7\nshell_material = \"steel\"\n\n"
         "[lifters]\ncount = 4\nprofile = \"rectangular\"\nheight_m = 0.012\nwidth_m = 0.01\nmaterial = \"steel\"\n\n"
         "[materials.steel]\ndensity_kg_m3 = 7800\nyoungs_modulus_Pa = 1e8\npoisson_ratio = 0.3\n\n"
         "[[media]]\nname = \"balls\"\ndiameter_m = 0.01\ncount = 60\nmaterial = \"steel\"\n\n"
         "[run]\nspinup_revolutions = 0\nmeasured_revolutions = 0.05\nallow_energy_mismatch = true\n\n" + ore;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

// A value out of range names the file, line and column, the key, the value and the allowed range; nothing runs.
TEST(GrindingConfig, AnOreValueOutOfRangeIsRefusedWithItsLine) {
  const std::string cfg = write("bad_A.toml", config("[ore]\nA = 150\nb = -1\n"));
  const cli_testing::Result r = cli_testing::run("evaluate " + cfg + " --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "bad_A.toml:31:5: ore.A: out of range (got 150; allowed (0, 100] %)")) << r.output;
  EXPECT_TRUE(has(r.output, "bad_A.toml:32:5: ore.b: out of range (got -1; allowed (0, 100] t/kWh)")) << r.output;
  EXPECT_FALSE(has(r.output, "net power")) << r.output;
}

// The cross-checks point at the table: a feed coarser than the top class, a target in the pan.
TEST(GrindingConfig, AFeedAboveTheTopSizeAndATargetInThePanAreRefused) {
  const std::string cfg = write("bad_feed.toml", config("[ore]\ntop_size_mm = 2\nfeed_F80_mm = 3\nsize_classes = 6\ntarget_P80_um = 100\n"));
  const cli_testing::Result r = cli_testing::run("grind " + cfg + " --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "bad_feed.toml:30:1: ore.feed_F80_mm: at or above the top size (got 3 mm; allowed below ore.top_size_mm = 2 mm)")) << r.output;
  EXPECT_TRUE(has(r.output, "ore.target_P80_um: within the pan of the size classes (got 100 um")) << r.output;
}

// Unknown keys are errors (a typo could cost a whole search), choices are listed.
TEST(GrindingConfig, AnUnknownOreKeyAndAnUnknownFamilyAreRefused) {
  const std::string cfg = write("typo.toml", config("[ore]\nA_percent = 50\nbreakage_function = \"whiten\"\n"));
  const cli_testing::Result r = cli_testing::run("evaluate " + cfg + " --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "ore.A_percent: unknown key (known: A, b, density_kg_m3,")) << r.output;
  EXPECT_TRUE(has(r.output, "ore.breakage_function: unknown value (got \"whiten\"; allowed: t10_rosin_rammler, austin)")) << r.output;
}

// The fracture-energy model's keys are checked like the other [ore] keys: file:line, the value, the allowed range
// with its unit; a value out of its choices lists them; nothing runs.
TEST(GrindingConfig, AFractureEnergyValueOutOfRangeIsRefusedWithItsLine) {
  const std::string cfg = write("bad_fracture.toml", config("[ore]\nbreakage_probability = \"fracture_energy\"\nfracture_sigma = 0\n"
                                                             "fracture_max_ratio = 1\nfracture_e_inf_J_kg = -5\nfracture_d0_mm = -1\n"
                                                             "fracture_phi = 6\nfracture_b_prime = 0\n"));
  const cli_testing::Result r = cli_testing::run("evaluate " + cfg + " --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "bad_fracture.toml:32:18: ore.fracture_sigma: out of range (got 0; allowed (0, 5])")) << r.output;
  EXPECT_TRUE(has(r.output, "bad_fracture.toml:33:22: ore.fracture_max_ratio: out of range (got 1; allowed (1, 1000000])")) << r.output;
  EXPECT_TRUE(has(r.output, "bad_fracture.toml:34:23: ore.fracture_e_inf_J_kg: out of range (got -5; allowed (0, 1000000] J/kg)")) << r.output;
  EXPECT_TRUE(has(r.output, "bad_fracture.toml:35:18: ore.fracture_d0_mm: out of range (got -1; allowed [0, 1000] mm)")) << r.output;
  EXPECT_TRUE(has(r.output, "bad_fracture.toml:36:16: ore.fracture_phi: out of range (got 6; allowed (0, 5])")) << r.output;
  EXPECT_TRUE(has(r.output, "bad_fracture.toml:37:20: ore.fracture_b_prime: out of range (got 0; allowed (0, 100])")) << r.output;
  EXPECT_FALSE(has(r.output, "net power")) << r.output;
  const std::string typo = write("bad_probability.toml", config("[ore]\nbreakage_probability = \"ufrj\"\n"));
  const cli_testing::Result t = cli_testing::run("evaluate " + typo + " --quiet");
  EXPECT_EQ(t.status, 2) << t.output;
  EXPECT_TRUE(has(t.output, "ore.breakage_probability: unknown value (got \"ufrj\"; allowed: t10, fracture_energy)")) << t.output;
}

// The same stored run ground with the UFRJ fracture-energy distribution instead of the threshold-free t10 relation:
// the weak collisions of 10 mm balls now break (almost) nothing, so the grind takes longer and more energy (or never
// reaches the target); fracture keys under the t10 model are ignored with a warning naming the key.
TEST(GrindCli, AFractureEnergyThresholdMakesTheSameRunGrindSlower) {
  const std::string cfg = write("fracture.toml", config("[ore]\nA = 60\n"));
  const std::string json = (dir() / "fracture_run.json").string();
  ASSERT_EQ(cli_testing::run("evaluate " + cfg + " --quiet --json " + json).status, 0);
  const std::string jk_json = (dir() / "jk_grind.json").string(), ufrj_json = (dir() / "ufrj_grind.json").string();
  ASSERT_EQ(cli_testing::run("grind " + cfg + " --from " + json + " --json " + jk_json).status, 0);
  const cli_testing::Result u = cli_testing::run("grind " + cfg + " --set ore.breakage_probability=fracture_energy --from " + json + " --json " + ufrj_json);
  ASSERT_EQ(u.status, 0) << u.output;
  EXPECT_TRUE(has(u.output, "fracture energy (UFRJ)       e50 = 100 J/kg x (1 + (3 mm / d)^1), sigma 0.8")) << u.output;
  std::ifstream j_in(jk_json), u_in(ufrj_json);
  const nlohmann::json j = nlohmann::json::parse(j_in), f = nlohmann::json::parse(u_in);
  for (std::size_t i = 0; i + 1 < j["classes"].size(); ++i)
    EXPECT_LT(f["classes"][i]["S_per_s"].get<double>(), j["classes"][i]["S_per_s"].get<double>()) << "class " << i;
  ASSERT_TRUE(j["time_to_target_s"].is_number()) << j.dump();
  EXPECT_TRUE(f["time_to_target_s"].is_null() || f["time_to_target_s"].get<double>() > j["time_to_target_s"].get<double>()) << f.dump();
  const cli_testing::Result warned = cli_testing::run("grind " + cfg + " --set ore.fracture_sigma=0.5 --from " + json);
  EXPECT_EQ(warned.status, 0) << warned.output;
  EXPECT_TRUE(has(warned.output, "ore.fracture_sigma: used by breakage_probability = \"fracture_energy\" only")) << warned.output;
}

// grind --from a file that is no evaluation JSON with grinding figures: refused, naming the file and the key.
TEST(GrindCli, FromAJsonWithoutSpectraIsRefused) {
  const std::string cfg = write("plain.toml", config("[ore]\nA = 60\n"));
  const std::string json = write("other.json", "{\"net_power_W\": 3}\n");
  const cli_testing::Result r = cli_testing::run("grind " + cfg + " --from " + json);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "other.json: grinding.spectra: missing")) << r.output;
  const cli_testing::Result missing = cli_testing::run("grind " + cfg + " --from " + (dir() / "none.json").string());
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_TRUE(has(missing.output, "none.json: cannot read the evaluation JSON (--from)")) << missing.output;
}

// evaluate writes the grinding figures and the spectra; grind --from them with the same ore gives the same
// figures without a DEM run, and a softer ore (twice b) grinds faster on the same spectra.
TEST(GrindCli, FromAStoredRunRedoesTheGrindForAChangedOre) {
  const std::string cfg = write("run.toml", config("[ore]\nA = 60\n"));
  const std::string json = (dir() / "run.json").string();
  const cli_testing::Result ev = cli_testing::run("evaluate " + cfg + " --quiet --json " + json);
  ASSERT_EQ(ev.status, 0) << ev.output;
  EXPECT_TRUE(has(ev.output, "specific energy to it")) << ev.output;
  std::ifstream in(json);
  const nlohmann::json stored = nlohmann::json::parse(in);
  ASSERT_TRUE(stored.contains("grinding"));
  ASSERT_TRUE(stored.contains("grinding_rate_t_h"));
  // a charge without ore media stores no split by material pair: nothing would read it
  EXPECT_FALSE(stored["grinding"]["spectra"].contains("window_by_kind_and_material_pair"));
  const std::string same_json = (dir() / "same.json").string(), soft_json = (dir() / "soft.json").string();
  const cli_testing::Result same = cli_testing::run("grind " + cfg + " --from " + json + " --json " + same_json);
  ASSERT_EQ(same.status, 0) << same.output;
  EXPECT_TRUE(has(same.output, "grinding rate (-75 um)")) << same.output;
  EXPECT_TRUE(has(same.output, " t/h at the start")) << same.output;
  std::ifstream s_in(same_json);
  const nlohmann::json s = nlohmann::json::parse(s_in);
  EXPECT_EQ(s["classes"].dump(), stored["grinding"]["classes"].dump());
  EXPECT_EQ(s["time_to_target_s"].dump(), stored["grinding"]["time_to_target_s"].dump());
  const cli_testing::Result soft = cli_testing::run("grind " + cfg + " --set ore.b=1.334 --from " + json + " --json " + soft_json);
  ASSERT_EQ(soft.status, 0) << soft.output;
  std::ifstream f_in(soft_json);
  const nlohmann::json f = nlohmann::json::parse(f_in);
  EXPECT_GT(f["classes"][0]["S_per_s"].get<double>(), 1.5 * s["classes"][0]["S_per_s"].get<double>());
  EXPECT_LT(f["time_to_target_s"].get<double>(), s["time_to_target_s"].get<double>());
  // --plots: the passing curves and the rates, as PNG
  const fs::path plots = dir() / "plots";
  const cli_testing::Result p = cli_testing::run("grind " + cfg + " --from " + json + " --plots " + plots.string());
  ASSERT_EQ(p.status, 0) << p.output;
  for (const char* name : {"grinding_passing.png", "breakage_rates.png"}) {
    std::ifstream png(plots / name, std::ios::binary);
    char magic[4] = {};
    png.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << name;
  }
}

// Every size class's row of the report keeps its four columns apart (range, S ± se, feed, at a time) by two
// spaces or more, also where S and its standard error both print in e-notation: two revolutions give each S a
// standard error, and the fine classes' "0.00981 ± 1.6e-04" ran into the feed column.
// ... and each cell that fits its column starts under its header: the feed column of a row with a standard
// error ("0.43 ± 0.0061", the ± two bytes and one column) sat a column left of the header and the "(pan)" row.
TEST(GrindCli, TheClassTableKeepsItsColumnsApartAndUnderTheirHeaders) {
  const std::string cfg = write("columns.toml", config("[ore]\nA = 60\n"));
  const std::string json = (dir() / "columns.json").string();
  const cli_testing::Result ev = cli_testing::run("evaluate " + cfg + " --set run.measured_revolutions=2 --quiet --json " + json);
  ASSERT_EQ(ev.status, 0) << ev.output;
  const cli_testing::Result g = cli_testing::run("grind " + cfg + " --set run.measured_revolutions=2 --from " + json);
  ASSERT_EQ(g.status, 0) << g.output;
  std::istringstream lines(g.output);
  int rows = 0, aligned = 0;
  std::size_t feed_column = 0;  // of "feed [%]" in the header, in terminal columns
  // the terminal column at which the third cell of `line` starts (cells are apart by two blanks or more)
  const auto third_cell = [](const std::string& line) {
    const std::string cells = std::regex_replace(line, std::regex("( {2,})"), "$1|");
    std::size_t bars = 0, at = 0;
    while (bars < 3 && at < cells.size()) bars += cells[at++] == '|';
    return liftopt::core::display_columns(cells.substr(0, at)) - bars;
  };
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  class [um]", 0) == 0) feed_column = liftopt::core::display_columns(line.substr(0, line.find("feed [%]")));
    if (!std::regex_search(line, std::regex("^  ([0-9.]+-[0-9.]+|0-[0-9.]+) "))) continue;
    ++rows;
    const std::string cells = std::regex_replace(line.substr(2), std::regex(" {2,}"), "|");
    EXPECT_EQ(std::count(cells.begin(), cells.end(), '|'), 3) << line;
    const std::string s_cell = cells.substr(cells.find('|') + 1, cells.find('|', cells.find('|') + 1) - cells.find('|') - 1);
    if (liftopt::core::display_columns(s_cell) + 2 > 19) continue;  // a long estimate pushes the next column on
    ++aligned;
    EXPECT_EQ(third_cell(line), feed_column) << line;
  }
  EXPECT_GT(rows, 10) << g.output;
  EXPECT_GT(aligned, 10) << g.output;
  EXPECT_TRUE(has(g.output, " ± ")) << g.output;
}

// Grinding figures only for an ore the config names: without [ore] evaluate prints none, a search on a grinding
// objective and grind itself are refused before any DEM time.
TEST(GrindingConfig, WithoutAnOreTableNothingIsGround) {
  const std::string cfg = write("no_ore.toml", config(""));
  const std::string json = (dir() / "no_ore.json").string();
  const cli_testing::Result ev = cli_testing::run("evaluate " + cfg + " --quiet --json " + json);
  ASSERT_EQ(ev.status, 0) << ev.output;
  EXPECT_FALSE(has(ev.output, "specific energy")) << ev.output;
  std::ifstream in(json);
  const nlohmann::json stored = nlohmann::json::parse(in);
  EXPECT_FALSE(stored.contains("grinding"));
  const cli_testing::Result g = cli_testing::run("grind " + cfg + " --quiet");
  EXPECT_EQ(g.status, 2) << g.output;
  EXPECT_TRUE(has(g.output, "grind needs an [ore] table")) << g.output;
  const std::string search = write("no_ore_search.toml", config("[search]\nobjectives = [\"specific_energy:min\", \"net_power:max\"]\n"
                                                                "\"lifters.height_m\" = { min = 0.008, max = 0.012 }\n"));
  const cli_testing::Result o = cli_testing::run("optimize " + search + " --budget 2 --archive " + (dir() / "no_ore.db").string());
  EXPECT_EQ(o.status, 2) << o.output;
  EXPECT_TRUE(has(o.output, "objective specific_energy needs an [ore] table")) << o.output;
  EXPECT_FALSE(fs::exists(dir() / "no_ore.db"));
}

// The same stored run ground as a continuous, perfectly mixed mill: it reports the residence time, the capacity at
// the target P80 and the product at a given feed rate, and needs more energy per tonne than the batch grind.
TEST(GrindCli, AContinuousMillFromTheSameRunReportsItsCapacityAndNeedsMoreEnergy) {
  const std::string cfg = write("continuous.toml", config("[ore]\nA = 60\n"));
  const std::string json = (dir() / "continuous_run.json").string();
  ASSERT_EQ(cli_testing::run("evaluate " + cfg + " --quiet --json " + json).status, 0);
  const std::string batch_json = (dir() / "batch_grind.json").string(), mixed_json = (dir() / "mixed_grind.json").string();
  ASSERT_EQ(cli_testing::run("grind " + cfg + " --from " + json + " --json " + batch_json).status, 0);
  const cli_testing::Result mixed =
      cli_testing::run("grind " + cfg + " --set ore.grind=continuous --set ore.feed_rate_t_h=0.001 --from " + json + " --json " + mixed_json);
  ASSERT_EQ(mixed.status, 0) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "grinding (continuous, perfectly mixed mill")) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "residence time to P80 = 150 um")) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "capacity at that P80")) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "product P80 at 0.001 t/h")) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "P80 against residence time:")) << mixed.output;
  std::ifstream b_in(batch_json), m_in(mixed_json);
  const nlohmann::json b = nlohmann::json::parse(b_in), m = nlohmann::json::parse(m_in);
  EXPECT_EQ(b["grind"], "batch");
  EXPECT_EQ(m["grind"], "continuous");
  ASSERT_TRUE(m["capacity_t_h"].is_number()) << m.dump();
  EXPECT_GT(m["time_to_target_s"].get<double>(), b["time_to_target_s"].get<double>());
  EXPECT_TRUE(m.contains("continuous_grind"));
  // a feed rate with a batch grind is ignored, with a warning naming the key
  const cli_testing::Result warned = cli_testing::run("grind " + cfg + " --set ore.feed_rate_t_h=2 --from " + json);
  EXPECT_EQ(warned.status, 0) << warned.output;
  EXPECT_TRUE(has(warned.output, "ore.feed_rate_t_h: used by grind = \"continuous\" only")) << warned.output;
  const cli_testing::Result bad = cli_testing::run("grind " + cfg + " --set ore.grind=plug --from " + json);
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_TRUE(has(bad.output, "ore.grind: unknown value (got \"plug\"; allowed: batch, continuous)")) << bad.output;
}

// The stored spectra went with the stored run's ore hold-up: grind --from a config whose hold-up differs (here
// half the interstitial filling, which also halves what a collision nips) says so and grinds with the stored one.
TEST(GrindCli, FromAStoredRunKeepsTheRunsOreHoldUp) {
  const std::string cfg = write("hold_up.toml", config("[ore]\nA = 60\n"));
  const std::string json = (dir() / "hold_up_run.json").string(), again = (dir() / "hold_up_again.json").string();
  const cli_testing::Result ev = cli_testing::run("evaluate " + cfg + " --quiet --json " + json);
  ASSERT_EQ(ev.status, 0) << ev.output;
  std::ifstream in(json);
  const nlohmann::json stored = nlohmann::json::parse(in);
  const double hold_up = stored["grinding"]["ore_hold_up_kg"].get<double>();
  ASSERT_GT(hold_up, 0);
  const cli_testing::Result g = cli_testing::run("grind " + cfg + " --set ore.interstitial_filling=0.5 --from " + json + " --json " + again);
  ASSERT_EQ(g.status, 0) << g.output;
  EXPECT_TRUE(has(g.output, "warning: " + json + ": its ore hold-up ")) << g.output;
  EXPECT_TRUE(has(g.output, "the stored run's is used")) << g.output;
  std::ifstream a_in(again);
  const nlohmann::json a = nlohmann::json::parse(a_in);
  EXPECT_DOUBLE_EQ(a["ore_hold_up_kg"].get<double>(), hold_up);
  // the same config as the run's: no warning
  const cli_testing::Result same = cli_testing::run("grind " + cfg + " --from " + json);
  ASSERT_EQ(same.status, 0) << same.output;
  EXPECT_FALSE(has(same.output, "warning")) << same.output;
}

namespace {

// The small mill of config() with 40 ore particles of 6 mm among its balls, as DEM media.
std::string ore_media_config(const std::string& ore) {
  std::string c = config(ore);
  const std::string media = "[[media]]\nname = \"ore\"\nkind = \"ore\"\ndiameter_m = 0.006\ncount = 40\nmaterial = \"ore\"\n\n"
                            "[materials.ore]\ndensity_kg_m3 = 2700\nyoungs_modulus_Pa = 1e8\npoisson_ratio = 0.25\n\n";
  return c.insert(c.find("[run]"), media);
}

std::size_t occurrences(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

}  // namespace

// With ore media the stored evaluation keeps the collisions split by kind and material pair and the run's
// materials, so grind --from gives the evaluation's own S_i; a file from before the split (its keys removed) still
// loads, says once that it takes every collision for a ball nip, and gives other rates.
TEST(GrindCli, FromAStoredRunWithOreMediaKeepsTheSplitByMaterialPair) {
  const std::string cfg = write("ore_media.toml", ore_media_config("[ore]\nA = 60\n"));
  const std::string json = (dir() / "ore_media_run.json").string(), again = (dir() / "ore_media_again.json").string();
  const cli_testing::Result ev = cli_testing::run("evaluate " + cfg + " --set run.measured_revolutions=0.1 --quiet --json " + json);
  ASSERT_EQ(ev.status, 0) << ev.output;
  EXPECT_TRUE(has(ev.output, " /s ball on ore (R_eff = R_b R_o / (R_b + R_o)); ")) << ev.output;
  nlohmann::json stored;
  {
    std::ifstream in(json);
    stored = nlohmann::json::parse(in);
  }
  const nlohmann::json& sp = stored["grinding"]["spectra"];
  ASSERT_TRUE(sp.contains("window_by_kind_and_material_pair")) << sp.dump();
  ASSERT_TRUE(sp["window_by_kind_and_material_pair"].contains("ball_ball"));
  EXPECT_EQ(sp["batches_by_kind_and_material_pair"].size(), sp["batches"].size());
  ASSERT_EQ(stored["grinding"]["capture_materials"].size(), 2u);
  EXPECT_EQ(stored["grinding"]["capture_materials"][0]["role"], "ore");
  EXPECT_EQ(stored["grinding"]["capture_materials"][1]["role"], "balls");

  const cli_testing::Result g = cli_testing::run("grind " + cfg + " --set run.measured_revolutions=0.1 --from " + json + " --json " + again);
  ASSERT_EQ(g.status, 0) << g.output;
  EXPECT_FALSE(has(g.output, "warning")) << g.output;
  nlohmann::json redone;
  {
    std::ifstream in(again);
    redone = nlohmann::json::parse(in);
  }
  EXPECT_EQ(redone["classes"].dump(), stored["grinding"]["classes"].dump());
  EXPECT_EQ(redone["S_per_s_by_batch"].dump(), stored["grinding"]["S_per_s_by_batch"].dump());
  EXPECT_EQ(redone["spectra"].dump(), sp.dump());

  // a file written before the split
  nlohmann::json old = stored;
  for (const char* key : {"material_count", "window_by_kind_and_material_pair", "batches_by_kind_and_material_pair"}) old["grinding"]["spectra"].erase(key);
  old["grinding"].erase("capture_materials");
  const std::string old_json = write("ore_media_old.json", old.dump(2));
  const std::string old_again = (dir() / "ore_media_old_again.json").string();
  const cli_testing::Result o = cli_testing::run("grind " + cfg + " --set run.measured_revolutions=0.1 --from " + old_json + " --json " + old_again);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(occurrences(o.output, "its spectra are split by pair kind only"), 1u) << o.output;
  EXPECT_TRUE(has(o.output, "every collision is taken for a ball nip")) << o.output;
  nlohmann::json fallback;
  {
    std::ifstream in(old_again);
    fallback = nlohmann::json::parse(in);
  }
  EXPECT_NE(fallback["classes"][0]["S_per_s"].get<double>(), stored["grinding"]["classes"][0]["S_per_s"].get<double>());
  EXPECT_GT(fallback["classes"][0]["S_per_s"].get<double>(), stored["grinding"]["classes"][0]["S_per_s"].get<double>())
      << "ore-ore and ore-wall collisions counted as ball nips again";
  // a pair index beyond the materials is refused, naming the key
  nlohmann::json bad = stored;
  bad["grinding"]["spectra"]["window_by_kind_and_material_pair"]["ball_ball"][0]["a"] = 7;
  const cli_testing::Result b = cli_testing::run("grind " + cfg + " --from " + write("ore_media_bad.json", bad.dump()));
  EXPECT_EQ(b.status, 2) << b.output;
  EXPECT_TRUE(has(b.output, "grinding.spectra.window_by_kind_and_material_pair.ball_ball[0].a: not a material index from 0 to 1")) << b.output;
}

// The grinding model tells ore from balls by material, so with an [ore] table ore media of a ball material are
// refused before any DEM time, naming the class and the material.
TEST(GrindingConfig, OreMediaOfTheBallsMaterialAreRefused) {
  std::string c = config("[ore]\nA = 60\n");
  c.insert(c.find("[run]"), "[[media]]\nname = \"ore\"\nkind = \"ore\"\ndiameter_m = 0.006\ncount = 40\nmaterial = \"steel\"\n\n");
  const cli_testing::Result r = cli_testing::run("evaluate " + write("shared.toml", c) + " --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "shared.toml: media[1].material: \"steel\" is also the material of the balls of media[0]")) << r.output;
  EXPECT_FALSE(has(r.output, "net power")) << r.output;
}
