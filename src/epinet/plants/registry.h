// The one registry of plants (like learning/strategy.cc's table of strategies): every plant a
// run can name, in the order of --help. Adding a plant is one implementation file of PlantSpec
// (plant_spec.h) and one line in registry.cc.
#pragma once

#include <string>
#include <vector>

#include "epinet/plants/plant_spec.h"

namespace epinet {

// Every registered plant, in registry order.
const std::vector<const PlantSpec*>& Plants();
// The plant named `name`.  @throws ConfigError naming the value and the choices.
const PlantSpec& FindPlant(const std::string& name);
// The plant of resolved settings.
inline const PlantSpec& PlantOf(const Settings& s) { return FindPlant(s.plant); }
// Every plant's name, for command-line choices.
std::vector<std::string> PlantNames();
// The plants of the paper (PlantSpec::paper_plant), for the paper's experiments.
std::vector<const PlantSpec*> PaperPlants();
// The plant a model given without a plant is (PlantSpec::takes_any_model).
const PlantSpec& AnyModelPlant();
// The plant the gap study, the renderer and linearize default to: the first paper plant whose
// gap axis sweeps (the cart-pole: a balancing task shows the gap and the controller at work).
const PlantSpec& DefaultStudyPlant();

}  // namespace epinet
