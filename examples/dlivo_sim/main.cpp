// dlivo_sim: writes a synthetic sequence folder (calib.yaml, imu0/, lidar0/, cam0/) with exact
// ground truth in gt/ (trajectories, per-point labels and instances, static and dynamic
// point clouds, clean IMU, IMU states, scene.json), and prints a one-line summary.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "dlivo_sim/write_sequence.hpp"

int main(int argc, char** argv) {
  CLI::App app{"dlivo_sim: generate a synthetic LiDAR-inertial-visual sequence with ground truth"};
  dlivo::sim::SequenceSpec spec;
  std::string out;
  bool no_movers = false, no_camera = false;
  app.add_option("--scene", spec.scene, "office, corridor, poster_wall or street")
      ->check(CLI::IsMember({"office", "corridor", "poster_wall", "street"}));
  app.add_option("--lidar", spec.lidar, "os1-32, avia or mid360")
      ->check(CLI::IsMember({"os1-32", "avia", "mid360"}));
  app.add_option("--motion", spec.motion,
                 "fixed, walk, drive (street only), walk-rest (stops for good after 4 s) or "
                 "walk-spin (a 90 degree turn in 0.3 s at 3.7 s)")
      ->check(CLI::IsMember({"fixed", "walk", "drive", "walk-rest", "walk-spin"}));
  app.add_option("--seconds", spec.seconds, "duration [s]")->check(CLI::PositiveNumber);
  app.add_option("--seed", spec.seed, "random seed");
  app.add_flag("--no-movers", no_movers, "no pedestrians or cars");
  app.add_flag("--no-camera", no_camera, "no camera images");
  app.add_flag("--crowd", spec.crowd, "pedestrians crossing close in front of the sensor");
  app.add_flag("--dense-crowd", spec.dense_crowd,
               "a stream of pedestrians walking one way around the sensor (most of every scan)");
  app.add_flag("--distortion", spec.camera_distortion, "radial-tangential camera lens");
  std::vector<std::string> faults;
  app.add_option("--fault", faults,
                 "inject a sensor fault (repeatable; times in s since the start): "
                 "lidar-dropout:FROM:TO, imu-gap:FROM:TO, camera-stop:T, empty-scans:FROM:TO, "
                 "nan-points:FROM:TO (gt/ keeps the clean truth)");
  app.add_option("--out", out, "output sequence folder")->required();
  CLI11_PARSE(app, argc, argv);
  spec.movers = !no_movers;
  spec.camera = !no_camera;
  try {
    dlivo::sim::FaultSpec fault;
    for (const std::string& f : faults) dlivo::sim::add_fault(fault, f);
    DLIVO_ENSURE(fault.ordered(),
                 "imu-disorder and scan-disorder cannot be written: a sequence folder's readers "
                 "require increasing stamps (the fault tests inject them in memory)");
    std::printf("%s\n", dlivo_sim::write_sequence(spec, out, fault).c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dlivo_sim: %s\n", e.what());
    return 1;
  }
}
