// epinet: episodically adapted network-based controllers (Mallik & Ching), on the paper's
// linear plants and on MuJoCo models. The umbrella header of the installed library; link
// epinet::epinet (find_package(epinet)).
#pragma once

#include "epinet/backends/factory.h"
#include "epinet/core/version.h"
#include "epinet/jobs/learn_job.h"
#include "epinet/known_model/lqr.h"
#include "epinet/learning/strategy.h"
#include "epinet/plants/problem.h"
#include "epinet/plants/registry.h"
#include "epinet/plants/resolve.h"
#include "epinet/setup/config_keys.h"
#include "epinet/setup/settings.h"
