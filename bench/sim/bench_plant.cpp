// Plant step time (one 1 ms physics step, sensors and people included).
#include <benchmark/benchmark.h>

#include "cocarry/sim/plant.hpp"

using namespace cocarry;
using namespace cocarry::sim;

static void stepPlant(benchmark::State& state, SolverType solver, double mass, bool with_people) {
  PlantConfig cfg;
  cfg.solver = solver;
  Plant plant(cfg);
  if (mass > 0) plant.attachObject(mass, with_people);
  if (with_people) plant.startScript(People::UserAndDemonstrator, 1);
  PlantInput in;
  in.v_ref << 0.5, 0.5, 0.5, 0.5, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01;
  for (auto _ : state) {
    plant.step(in);
    benchmark::DoNotOptimize(plant.sample().ft_wrist);
  }
  state.SetLabel(with_people ? "box + user + demonstrator" : (mass > 0 ? "payload" : "no object"));
}

BENCHMARK_CAPTURE(stepPlant, dantzig_none, SolverType::Dantzig, 0.0, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(stepPlant, dantzig_payload_3kg, SolverType::Dantzig, 3.0, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(stepPlant, dantzig_box_people_3kg, SolverType::Dantzig, 3.0, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(stepPlant, pgs50_none, SolverType::PGS, 0.0, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(stepPlant, pgs50_box_people_3kg, SolverType::PGS, 3.0, true)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
