#include "commands.hpp"
namespace aerom::app { void registerSimulateCommand(CLI::App&) {} }
