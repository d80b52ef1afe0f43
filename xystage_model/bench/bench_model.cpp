// Google Benchmark of the model: one assembly + modal solve of the full stage, and one full optimisation.
// Built, never run by ctest: rosrun xystage_model bench_model
#include <benchmark/benchmark.h>

#include <string>

#include "xystage_model/config.h"
#include "xystage_model/design.h"
#include "xystage_model/stage_model.h"

using namespace xystage_model;

namespace {
const xystage_params::YamlParams& files() {
  static const xystage_params::YamlParams f = modelFiles(std::string(XYSTAGE_CONFIG_DIR) + "/stage_geometry.yaml",
                                                         std::string(XYSTAGE_CONFIG_DIR) + "/model.yaml");
  return f;
}

const Mechanism& stage() {
  static const Mechanism m = loadMechanism(files().tree(""), "stage_geometry");
  return m;
}

const ModelConfig& config() {
  static const ModelConfig c = loadModelConfig(files().tree(""), "");
  return c;
}

void assemblyAndModalSolve(benchmark::State& state) {
  for (auto _ : state) {
    const StageModel model(stage(), config().parameters);
    benchmark::DoNotOptimize(model.modes());
  }
  state.SetLabel(std::to_string(stage().dof()) + " DOF");
}
BENCHMARK(assemblyAndModalSolve)->Unit(benchmark::kMillisecond);

void designEvaluation(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(evaluateDesign(stage(), config().parameters, config().design));
  }
}
BENCHMARK(designEvaluation)->Unit(benchmark::kMillisecond);

void fullOptimisation(benchmark::State& state) {
  int evaluations = 0;
  for (auto _ : state) {
    const OptimizationResult r = optimizeDesign(stage(), config().parameters, config().design, config().optimizer);
    evaluations = r.total_evaluations;
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(std::to_string(config().optimizer.start_points.size()) + " starts, " + std::to_string(evaluations) +
                 " evaluations, " + config().optimizer.algorithm);
}
BENCHMARK(fullOptimisation)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
