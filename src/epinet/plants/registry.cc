#include "epinet/plants/registry.h"

#include "epinet/core/error.h"

namespace epinet {

// One line per plant: its spec (defined in its own file).
const PlantSpec& PointMassPlant();  // pointmass.cc
const PlantSpec& CartPolePlant();   // cartpole.cc
const PlantSpec& MjcfPlant();       // mjcf.cc

const std::vector<const PlantSpec*>& Plants() {
  static const std::vector<const PlantSpec*> plants = {&PointMassPlant(), &CartPolePlant(), &MjcfPlant()};
  return plants;
}

const PlantSpec& FindPlant(const std::string& name) {
  std::string choices;
  for (const PlantSpec* p : Plants()) {
    if (name == p->name()) return *p;
    choices += (choices.empty() ? "" : ", ") + std::string(p->name());
  }
  throw ConfigError("unknown plant \"" + name + "\" (expected one of " + choices + ")");
}

std::vector<std::string> PlantNames() {
  std::vector<std::string> out;
  for (const PlantSpec* p : Plants()) out.push_back(p->name());
  return out;
}

std::vector<const PlantSpec*> PaperPlants() {
  std::vector<const PlantSpec*> out;
  for (const PlantSpec* p : Plants())
    if (p->paper_plant()) out.push_back(p);
  return out;
}

const PlantSpec& DefaultStudyPlant() {
  for (const PlantSpec* p : PaperPlants())
    if (p->Gap().sweep) return *p;
  return *PaperPlants().front();
}

const PlantSpec& AnyModelPlant() {
  for (const PlantSpec* p : Plants())
    if (p->takes_any_model()) return *p;
  throw ConfigError("no registered plant takes any model");
}

}  // namespace epinet
