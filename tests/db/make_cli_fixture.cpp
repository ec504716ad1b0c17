// Writes the libraries the rb-media CLI tests run against: good.rblib (two media with known
// counts), broken.rblib (one derived image blob that does not decode) and old.rblib (empty,
// one schema version behind, as the previous release's SQL made it).
#include <iostream>

#include "helpers.hpp"
#include "realbrush/db/library.hpp"

using namespace realbrush::db;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_cli_fixture DIR\n";
    return 2;
  }
  std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  for (const char* f : {"good.rblib", "broken.rblib", "out.rblib", "other.rblib", "new.rblib", "old.rblib", "split.rblib"})
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(dir / (std::string(f) + suffix));
  for (int v = 1; v < schemaVersion(); ++v) std::filesystem::remove(dir / ("old.rblib.v" + std::to_string(v) + "-backup"));
  try {
    for (const char* name : {"good.rblib", "broken.rblib"}) {
      auto lib = Library::create(dir / name);
      auto oil = rbtest::fillSmall(lib, "oil", 1);
      Exemplar e = lib.exemplar(oil.exemplar);
      for (int i = 0; i < 3; ++i) {
        e.name = "oil-shape-" + std::to_string(i);
        auto id = lib.addExemplar(e);
        lib.replaceDerived(id, {{"crop", {}, "{}"}}, ExemplarState::Extracted);
      }
      e.name = "oil-smear-0";
      e.role = Role::Smear;
      lib.markFailed(lib.addExemplar(e), "no crossing found");
      rbtest::fillSmall(lib, "charcoal", 2);
    }
    {
      // Exemplars named as rb-capture split names them, one of each state; quality records as
      // rb-annotate writes them.
      auto lib = Library::create(dir / "split.rblib");
      auto ink = rbtest::fillSmall(lib, "ink", 4);
      lib.deleteExemplar(ink.exemplar);
      Exemplar e;
      e.medium_id = ink.medium;
      e.capture_id = ink.capture;
      e.annotation.region = {4, 4, 32, 20};
      const std::string q = R"({"stroke":{"spine_offset":0.04,"rib_crossings":0,"rib_coverage":0.97,)"
                            R"("folded_before_repair":0.0,"repair_shift":0.01,"suspect":""}})";
      e.name = "sheet-01";
      lib.replaceDerived(lib.addExemplar(e), {{"quality", {}, q}}, ExemplarState::Extracted);
      e.name = "sheet-02";
      lib.replaceDerived(lib.addExemplar(e), {{"quality", {}, q}}, ExemplarState::Suspect,
                         "spine runs 41% of the stroke's width off the mask's middle (limit 25%)");
      e.name = "sheet-03";
      lib.markFailed(lib.addExemplar(e), "stroke: stroke is cut by the photo's edge");
    }
    auto other = Library::create(dir / "other.rblib");
    rbtest::fillSmall(other, "oil", 3);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  // A derived PNG cut short: check must report it.
  auto png = encodePng(rbtest::noiseImage(32, 32, CV_8UC1, 4));
  std::string hex;
  for (std::size_t i = 0; i < png.size() / 2; ++i) {
    char h[3];
    std::snprintf(h, 3, "%02x", png[i]);
    hex += h;
  }
  rbtest::rawExec(dir / "broken.rblib", "UPDATE derived SET image = x'" + hex + "' WHERE exemplar_id = 2");
  // The previous schema version, made with that version's SQL.
  rbtest::makeOldLibrary(dir / "old.rblib", schemaVersion() - 1);
  return 0;
}
