// aerom: trajectory planning of an aerial robotic manipulator (see README.md).
#include <iostream>

#include "aerom/planning.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"aerom: free-floating kinematics, base-pose integration and HPSO trajectory planning "
               "for an aerial robotic manipulator"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("aerom ") + aerom::versionString());
  app.option_defaults()->always_capture_default();  // every --help shows each option's default
  aerom::app::registerRobotCommands(app);
  aerom::app::registerSimulateCommand(app);
  aerom::app::registerSearchBenchCommand(app);
  aerom::app::registerPlanCommands(app);
  aerom::app::registerSensitivityCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const aerom::app::NotFeasibleError& e) {
    std::cerr << "aerom: " << e.what() << "\n";
    return aerom::app::kExitNotFeasible;
  } catch (const std::exception& e) {
    std::cerr << "aerom: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
