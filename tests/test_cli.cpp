// Tests of the aerom program: exit codes, error messages, file contracts, atomic outputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "aerom/kinematics.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

namespace fs = std::filesystem;
using test::runAerom;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aerom_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << content;
    return p.string();
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path dir_;
};

const std::string kRobot = test::paperRobotPath();

// The bad-input corpus: tests/data/bad/expected.tsv names each file, the command and the message.
TEST_F(CliTest, CorpusIsRefusedWithTheFieldAndNoOutput) {
  const fs::path corpus = fs::path(AEROM_SOURCE_DIR) / "tests" / "data" / "bad";
  std::ifstream table(corpus / "expected.tsv");
  ASSERT_TRUE(table) << "tests/data/bad/expected.tsv missing";
  auto fill = [](std::string s, const std::string& key, const std::string& value) {
    for (auto p = s.find(key); p != std::string::npos; p = s.find(key, p + value.size())) s.replace(p, key.size(), value);
    return s;
  };
  std::string line;
  int files = 0;
  while (std::getline(table, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto t1 = line.find('\t'), t2 = line.find('\t', t1 + 1);
    ASSERT_NE(t2, std::string::npos) << "bad line in expected.tsv: " << line;
    const std::string file = (corpus / line.substr(0, t1)).string();
    ASSERT_TRUE(fs::exists(file)) << file;
    const fs::path out = dir_ / ("out_" + std::to_string(files));
    const std::string cmd = fill(fill(fill(line.substr(t1 + 1, t2 - t1 - 1), "{file}", file), "{out}", out.string()),
                                 "{robot}", kRobot);
    const auto r = runAerom(cmd);
    EXPECT_NE(r.exit_code, 0) << cmd;
    const std::string want = "aerom: error: " + file + ": " + line.substr(t2 + 1);
    EXPECT_NE(r.output.find(want), std::string::npos) << cmd << "\nwant: " << want << "\ngot:  " << r.output;
    EXPECT_FALSE(fs::exists(out)) << cmd << ": wrote " << out;
    // `aerom check` refuses a bad case as plan does, with the same message; except where plan
    // finds the fault by evaluating the cost (a weight that overflows), which check does not do.
    if (cmd.rfind("plan ", 0) == 0 && line.substr(0, t1) != "case-weight-overflow.yaml") {
      const auto checked = runAerom("check " + file);
      EXPECT_NE(checked.exit_code, 0) << "check " << file;
      EXPECT_NE(checked.output.find(want), std::string::npos) << "check " << file << "\ngot: " << checked.output;
    }
    ++files;
  }
  EXPECT_GE(files, 16);
}

TEST_F(CliTest, CheckPrintsTheInputsAsUsedAndPlansNothing) {
  const std::string c = (fs::path(AEROM_SOURCE_DIR) / "examples" / "case4-ee-general.yaml").string();
  const auto r = runAerom("check " + c);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(c + ": ok: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("general formulation of degree 10, 36 decision variables, T 20 s, 6 equality"), std::string::npos)
      << r.output;
  // The inputs as used, as plan's summary.json holds them.
  const nlohmann::json echo = nlohmann::json::parse(r.output.substr(r.output.find("\n{") + 1));
  EXPECT_EQ(echo["trajectory"]["degree"], 10);
  EXPECT_EQ(echo["refine"]["accuracy_rounds"], 4);
}

TEST_F(CliTest, SymlinkedOutIsRefusedAndItsTargetKept) {
  // A link to an earlier output was replaced by a real folder (exit 0) while its target kept the
  // old results; a dangling link failed with "cannot move into place: Not a directory".
  const std::string c = (fs::path(AEROM_SOURCE_DIR) / "examples" / "case1.yaml").string();
  const fs::path real = dir_ / "real", link = dir_ / "link", dangling = dir_ / "dangling";
  ASSERT_EQ(runAerom("plan " + c + " --out " + real.string() + " --quiet").exit_code, 0);
  const std::string before = read(real / "summary.json");
  fs::create_directory_symlink(real, link);
  fs::create_directory_symlink(dir_ / "nowhere", dangling);
  for (const fs::path& out : {link, dangling}) {
    const auto r = runAerom("plan " + c + " --out " + out.string() + " --quiet");
    EXPECT_NE(r.exit_code, 0) << out;
    EXPECT_NE(r.output.find(out.string() + ": is a symbolic link"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::is_symlink(fs::symlink_status(out))) << out << " was replaced";
  }
  EXPECT_EQ(read(real / "summary.json"), before);
  EXPECT_FALSE(fs::exists(dir_ / "nowhere"));
}

TEST_F(CliTest, QuietPlansStillPrintTheirWarnings) {
  // --quiet had dropped the warnings with the progress lines: a torque limit no motion can respect
  // at rest, say, left no trace on the terminal. The paper's URDF warns of three inertias.
  const std::string c = (fs::path(AEROM_SOURCE_DIR) / "examples" / "case1.yaml").string();
  const auto r = runAerom("plan " + c + " --out " + (dir_ / "out").string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("link 'link2': inertia breaks the triangle inequality"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("search iteration"), std::string::npos) << r.output;  // and no progress
}

TEST_F(CliTest, RequireFeasibleExitsThreeOnAPlanOverTheLimitsWithItsFolderWritten) {
  // `plan` exits 0 whatever the verdict; --require-feasible makes a plan over the limits (no
  // degree-8 curve keeps hex3-too-fast's) exit 3, its folder still written, and a feasible one 0.
  const std::string over = (fs::path(AEROM_SOURCE_DIR) / "tests" / "data" / "hex3-too-fast.yaml").string();
  const fs::path out = dir_ / "over";
  const auto r = runAerom("plan " + over + " --out " + out.string() + " --quiet --require-feasible");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(out.string() + ": --require-feasible: the plan is not feasible: its verdict is 'limits not "
                                         "respected' (the folder is written for inspection)"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(nlohmann::json::parse(read(out / "summary.json"))["refine"]["verdict"], "limits not respected");
  EXPECT_EQ(runAerom("plan " + over + " --out " + (dir_ / "again").string() + " --quiet").exit_code, 0);
  const std::string ok = (fs::path(AEROM_SOURCE_DIR) / "examples" / "case1.yaml").string();
  const auto f = runAerom("plan " + ok + " --out " + (dir_ / "ok").string() + " --quiet --require-feasible");
  EXPECT_EQ(f.exit_code, 0) << f.output;
}

TEST_F(CliTest, PenaltyWeightNearTheLargestDoubleStillPlans) {
  // w_ee_position 1e308: each fitness is finite, their sum in the convergence log's mean was not.
  const std::string c = (fs::path(AEROM_SOURCE_DIR) / "tests" / "data" / "case-ee-penalty-near-max.yaml").string();
  const fs::path out = dir_ / "out";
  const auto r = runAerom("plan " + c + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(s["refine"]["verdict"], "reached");
  EXPECT_LE(s["end_effector"]["final"]["position_error_m"].get<double>(), 1e-9);
  EXPECT_NE(read(out / "convergence.csv").find("e+30"), std::string::npos);  // the means, near 1e307
}

TEST_F(CliTest, EmptyAlgorithmOverrideIsRefused) {
  // `--algorithm ''` was taken as "not given" and the case's algorithm ran, exit 0.
  const std::string c = (fs::path(AEROM_SOURCE_DIR) / "examples" / "case2.yaml").string();
  const fs::path out = dir_ / "out";
  const auto r = runAerom("plan " + c + " --out " + out.string() + " --quiet --algorithm ''");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--algorithm: search algorithm '' is not one of"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliTest, SubnormalStatesAreAccepted) {
  // 4.9e-324 is a finite double (the smallest subnormal); strtod reports ERANGE for it.
  const std::string states = write("sub.csv", "q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6\n"
                                              "0,0,0,0,0,0,4.9e-324,0,0,0,0,1e-320\n");
  const auto r = runAerom("base-twist --robot " + kRobot + " --states " + states + " --out " + (dir_ / "t.csv").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "t.csv"));
}

TEST_F(CliTest, RobotSummaryAndStrictMode) {
  const auto ok = runAerom("robot " + kRobot);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("total mass: 90.6 kg"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("end effector: 'tool0'"), std::string::npos);
  EXPECT_NE(ok.output.find("3 warning(s)"), std::string::npos);
  EXPECT_NE(ok.output.find("joints: 6 revolute\n"), std::string::npos) << ok.output;
  // The whole inertia tensor: the example base has products of inertia (the URDF's ixy, ixz, iyz),
  // which a diagonal alone hid.
  EXPECT_NE(ok.output.find("mass 80 kg, inertia (ixx, iyy, izz; ixy, ixz, iyz) (44, 43, 26; 0.3, 0.4, 0.3) kg m^2"),
            std::string::npos)
      << ok.output;
  // link1's URDF tensor (5.2e-3, 7.6e-3, 3.5e-3; 1.9e-5, 2.3e-4, 2.8e-5) in its inertial frame,
  // turned into the link axes by the inertial origin's roll of 90 deg.
  EXPECT_NE(ok.output.find("(0.0052, 0.0035, 0.0076; -0.00023, 1.9e-05, -2.8e-05) kg m^2 about its CoM, link axes"),
            std::string::npos)
      << ok.output;
  // A continuous joint is counted as such, not as a revolute one.
  std::string urdf = read(kRobot);
  const std::string revolute = "type=\"revolute\"";
  urdf.replace(urdf.find(revolute), revolute.size(), "type=\"continuous\"");
  const auto one_continuous = runAerom("robot " + write("continuous.urdf", urdf));
  EXPECT_EQ(one_continuous.exit_code, 0) << one_continuous.output;
  EXPECT_NE(one_continuous.output.find("joints: 5 revolute, 1 continuous\n"), std::string::npos) << one_continuous.output;
  const auto strict = runAerom("robot --strict " + kRobot);
  EXPECT_NE(strict.exit_code, 0);
  EXPECT_NE(strict.output.find("triangle inequality"), std::string::npos) << strict.output;
}

TEST_F(CliTest, LockedJointsOnEveryCommandThatLoadsARobot) {
  // tests/data/quad_rotors_gripper.urdf: rotors and fingers branch off the arm until locked.
  const std::string quad = test::sourcePath("tests/data/quad_rotors_gripper.urdf");
  std::string lock;
  for (const char* j : {"rotor_0_joint", "rotor_1_joint", "rotor_2_joint", "rotor_3_joint", "finger_left_joint",
                        "finger_right_joint"})
    lock += std::string(" --lock ") + j;
  const auto refused = runAerom("robot " + quad);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("branching tree"), std::string::npos) << refused.output;
  const auto ok = runAerom("robot " + quad + lock);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("joints: 2 revolute\n"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("locked (fixed at 0): 'rotor_0_joint'"), std::string::npos) << ok.output;
  const auto typo = runAerom("robot " + quad + lock + " --lock rotor_9_joint");
  EXPECT_NE(typo.exit_code, 0);
  EXPECT_NE(typo.output.find("locked joint 'rotor_9_joint': no joint of that name"), std::string::npos) << typo.output;
  const std::string states = write("quad.csv", "q1,q2,qd1,qd2\n0.1,0.2,0.3,-0.4\n");
  const auto twist = runAerom("base-twist --robot " + quad + lock + " --states " + states);
  EXPECT_EQ(twist.exit_code, 0) << twist.output;
  EXPECT_NE(twist.output.find("wx,wy,wz,vx,vy,vz\n"), std::string::npos) << twist.output;
  const std::string traj = write("quad.json", R"({"T": 2, "degree": 5, "mode": "free",
    "control_points": [[0, 0, 0, 0.5, 0.5, 0.5], [0, 0, 0, -0.5, -0.5, -0.5]]})");
  const auto sim = runAerom("simulate --robot " + quad + lock + " --trajectory " + traj + " --integrator magnus6 --out " +
                            (dir_ / "sim").string());
  EXPECT_EQ(sim.exit_code, 0) << sim.output;
  EXPECT_NE(read((dir_ / "sim" / "summary.json").string()).find("rotor_3_joint"), std::string::npos);
  const auto sens = runAerom("sensitivity --robot " + quad + lock + " --trajectory " + traj + " --out " +
                             (dir_ / "sens").string());
  EXPECT_EQ(sens.exit_code, 0) << sens.output;
}

TEST_F(CliTest, BadRobotFilesExitNonZeroNamingTheFile) {
  const auto missing = runAerom("robot " + (dir_ / "none.urdf").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("none.urdf"), std::string::npos);
  const std::string bad = write("bad.urdf", "<robot name='x'><link name='a'>");
  const auto malformed = runAerom("robot " + bad);
  EXPECT_NE(malformed.exit_code, 0);
  EXPECT_NE(malformed.output.find("bad.urdf: not a valid URDF"), std::string::npos) << malformed.output;
}

TEST_F(CliTest, BaseTwistCsvContract) {
  const std::string states = write("states.csv",
                                   "q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6\n"
                                   "0.1,0.2,0.3,0.4,0.5,0.6,0.01,-0.02,0.03,-0.04,0.05,-0.06\n"
                                   "0,0,0,0,0,0,1,0,0,0,0,0\n");
  const std::string out = (dir_ / "twist.csv").string();
  const auto r = runAerom("base-twist --robot " + kRobot + " --states " + states + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(read(out));
  std::string header, row1;
  std::getline(lines, header);
  std::getline(lines, row1);
  EXPECT_EQ(header, "wx,wy,wz,vx,vy,vz");
  // Values equal to the library's to the last bit (17 significant digits round-trip doubles).
  const RobotModel m = test::paperRobot();
  KinematicsData d(m);
  VecX<double> q(6), qd(6);
  q << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  qd << 0.01, -0.02, 0.03, -0.04, 0.05, -0.06;
  const BaseTwist<double> tw = baseTwist(m, d, q, qd);
  std::vector<double> vals;
  std::stringstream ss(row1);
  std::string cell;
  while (std::getline(ss, cell, ',')) vals.push_back(std::stod(cell));
  ASSERT_EQ(vals.size(), 6u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(vals[k], tw.angular[k]);
    EXPECT_EQ(vals[3 + k], tw.linear[k]);
  }
  // Wrong header, NaN cell: clear errors, nothing written.
  const std::string badh = write("badh.csv", "q1,q2\n0,0\n");
  const auto e1 = runAerom("base-twist --robot " + kRobot + " --states " + badh + " --out " + (dir_ / "x.csv").string());
  EXPECT_NE(e1.exit_code, 0);
  EXPECT_NE(e1.output.find("header"), std::string::npos);
  const std::string nan = write("nan.csv", "q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6\n0,0,nan,0,0,0,0,0,0,0,0,0\n");
  const auto e2 = runAerom("base-twist --robot " + kRobot + " --states " + nan + " --out " + (dir_ / "x.csv").string());
  EXPECT_NE(e2.exit_code, 0);
  EXPECT_NE(e2.output.find("column 'q3'"), std::string::npos) << e2.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.csv"));
  // --out naming a folder: refused before anything is written (it said "cannot move into place:
  // Success", the clean-up's code in place of the rename's).
  const fs::path folder = dir_ / "a-folder";
  fs::create_directories(folder);
  for (const std::string& given : {folder.string(), folder.string() + "/"}) {
    const auto e3 = runAerom("base-twist --robot " + kRobot + " --states " + states + " --out " + given);
    EXPECT_NE(e3.exit_code, 0) << given;
    EXPECT_NE(e3.output.find(given + ": is a folder; give a file's name"), std::string::npos) << e3.output;
  }
  EXPECT_TRUE(fs::is_empty(folder));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "left: " << e.path();
}

const std::string kTraj = R"({"T": 20, "degree": 5,
  "control_points": [[0,0,0,0.1,0.1,0.1],[0,0,0,0.2,0.2,0.2],[0,0,0,0.1,0.1,0.1],
                     [0,0,0,0.1,0.1,0.1],[0,0,0,0.1,0.1,0.1],[0,0,0,0.1,0.1,0.1]],
  "base_initial": {"position_m": [0, 0, 0], "rpy_deg": [0, 0, 0]}})";

TEST_F(CliTest, SimulateWritesTrajectoryAndSummary) {
  const std::string traj = write("traj.json", kTraj);
  for (const char* integ : {"cvode-adams", "cvode-bdf", "rk4", "lie"}) {
    const fs::path out = dir_ / integ;
    const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --integrator " + integ +
                            " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto summary = nlohmann::json::parse(read(out / "summary.json"));
    EXPECT_EQ(summary["integrator"], integ);
    EXPECT_LT(summary["drift"]["system_com_m"].get<double>(), 1e-7);
    std::istringstream csv(read(out / "trajectory.csv"));
    std::string header;
    std::getline(csv, header);
    EXPECT_EQ(header,
              "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,px,py,pz,qw,qx,qy,qz,"
              "roll,pitch,yaw,ee_px,ee_py,ee_pz,tau1,tau2,tau3,tau4,tau5,tau6");
  }
}

TEST_F(CliTest, SimulateAndSensitivityTakeTheModeFromTheTrajectoryFile) {
  // A plan records its base mode: a fixed-base trajectory simulates fixed without --mode (it used
  // to default to free, moving the base of case 1's plan); --mode still overrides; a bad mode is
  // refused naming the field.
  std::string fixed = kTraj;
  fixed.replace(fixed.find(R"("base_initial")"), 14, R"("mode": "fixed", "base_initial")");
  const std::string traj = write("fixed.json", fixed);
  for (const std::string& extra : {std::string(), std::string(" --mode free")}) {
    const fs::path out = dir_ / ("out" + std::to_string(extra.size()));
    const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + extra + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto s = nlohmann::json::parse(read(out / "summary.json"));
    EXPECT_EQ(s["mode"], extra.empty() ? "fixed" : "free");
    // So does sensitivity (it took every file as free): a held base's sensitivities are all zero.
    const fs::path sens_out = dir_ / ("sens" + std::to_string(extra.size()));
    const auto sens = runAerom("sensitivity --robot " + kRobot + " --trajectory " + traj + extra + " --out " +
                               sens_out.string());
    ASSERT_EQ(sens.exit_code, 0) << sens.output;
    const auto ss = nlohmann::json::parse(read(sens_out / "summary.json"));
    EXPECT_EQ(ss["mode"], extra.empty() ? "fixed" : "free");
    std::istringstream m(read(sens_out / "sensitivity.csv"));
    std::string row;
    std::getline(m, row);  // header
    double largest = 0;
    while (std::getline(m, row)) {
      std::istringstream cells(row);
      std::string cell;
      std::getline(cells, cell, ',');  // the output's name
      while (std::getline(cells, cell, ',')) largest = std::max(largest, std::abs(std::stod(cell)));
    }
    if (extra.empty()) {
      EXPECT_EQ(largest, 0.0);
      EXPECT_NE(sens.output.find("base fixed); "), std::string::npos) << sens.output;
      EXPECT_NE(sens.output.find("every entry 0, as the central differences"), std::string::npos) << sens.output;
    } else {
      EXPECT_GT(largest, 1e-3);  // the free base moves with the path
    }
  }
  std::string bad = kTraj;
  bad.replace(bad.find(R"("base_initial")"), 14, R"("mode": "floating", "base_initial")");
  const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + write("bad.json", bad) + " --out " +
                          (dir_ / "bad").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("bad.json: mode: expected \"free\" or \"fixed\""), std::string::npos) << r.output;
}

TEST_F(CliTest, VersionAndDefaultsInHelp) {
  const auto v = runAerom("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.output.find("aerom 0."), std::string::npos) << v.output;
  // Every --help shows the defaults, taken from the library's structs.
  const auto h = runAerom("simulate --help");
  EXPECT_NE(h.output.find("=cvode-adams"), std::string::npos) << h.output;
  EXPECT_NE(h.output.find("=201"), std::string::npos) << h.output;
  const auto sh = runAerom("sensitivity --help");
  EXPECT_NE(sh.output.find("=1e-12"), std::string::npos) << sh.output;
  EXPECT_NE(sh.output.find("=control-points"), std::string::npos) << sh.output;
}

TEST_F(CliTest, SimulateWarnsWhenThePathLeavesTheJointLimits) {
  // Joint 3 to 7 rad (401 deg) against the robot's +-170 deg: simulated, with a warning naming the
  // file and the joint, and the exact range in summary.json.
  std::string leaving = kTraj;
  leaving.replace(leaving.find("[0,0,0,0.1,0.1,0.1],\n                     [0,0,0,0.1"), 21, "[0,0,0,7.0,7.0,7.0],");
  const std::string traj = write("leaving.json", leaving);
  const fs::path out = dir_ / "out";
  const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("aerom: warning: " + traj + ": joint 3 ('joint3') leaves its limits [-170, 170] deg"),
            std::string::npos)
      << r.output;
  const auto s = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_FALSE(s["joint_limits"]["respected"].get<bool>());
  EXPECT_NEAR(s["joint_limits"]["joints"][2]["range_deg"][1].get<double>(), 7.0 * 180 / M_PI, 1e-9);
  EXPECT_TRUE(s["joint_limits"]["joints"][0]["respected"].get<bool>());
  // The path within the limits: no warning.
  const auto ok = runAerom("simulate --robot " + kRobot + " --trajectory " + write("ok.json", kTraj) + " --out " +
                           (dir_ / "ok").string());
  EXPECT_EQ(ok.output.find("warning"), std::string::npos) << ok.output;
}

TEST_F(CliTest, MalformedTrajectoryFilesNameTheField) {
  struct Case {
    std::string json, field;
  };
  const std::vector<Case> cases = {
      {R"({"T": 20, "degree": 5, "control_points": [[0,0,0,0,0,0]]})", "control_points: 1 rows"},
      {R"({"T": 0, "degree": 5, "control_points": []})", "T: must be in [0.001, 1000000] s (got 0)"},
      {R"({"T": -3, "degree": 5, "control_points": []})", "T: must be in [0.001, 1000000] s (got -3)"},
      {R"({"T": 20, "degree": 5, "control_points": [[0,0,0,0,0,NaN]]})", "not valid JSON"},
      {R"({"T": 1e999, "degree": 5, "control_points": []})", "number overflow"},
      {R"({"T": 20, "degree": 5, "control_points": [[0,0,0,0,0,"nan"],[0,0,0,0,0,0],[0,0,0,0,0,0],
          [0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0]]})", "control_points[0][5]: expected a number"},
      {R"({"T": 20, "degree": 5, "control_points": [[0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],
          [0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0]]})", "control_points[0]: expected 6 numbers"},
      {R"({"T": 20, "degree": 5, "control_point": []})", "control_point: unknown field"},
  };
  int k = 0;
  for (const auto& c : cases) {
    const std::string traj = write("t" + std::to_string(k++) + ".json", c.json);
    const fs::path out = dir_ / "out";
    const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --out " + out.string());
    EXPECT_NE(r.exit_code, 0) << c.json;
    EXPECT_NE(r.output.find(traj), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.field), std::string::npos) << "want '" << c.field << "' in: " << r.output;
    EXPECT_FALSE(fs::exists(out)) << "a failed run must leave no output";
  }
}

TEST_F(CliTest, AnOutputSetIsReplacedWholeAndAForeignFolderIsRefused) {
  const std::string traj = write("traj.json", kTraj);
  const fs::path out = dir_ / "sim";
  const std::string cmd = "simulate --robot " + kRobot + " --trajectory " + traj + " --out " + out.string();
  ASSERT_EQ(runAerom(cmd).exit_code, 0);
  EXPECT_TRUE(fs::exists(out / ".aerom-output"));
  std::ofstream(out / "stale.csv") << "from an earlier run\n";
  const auto again = runAerom(cmd + " --integrator rk4");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_FALSE(fs::exists(out / "stale.csv")) << "the whole set is replaced";
  EXPECT_EQ(nlohmann::json::parse(read(out / "summary.json"))["integrator"], "rk4");
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "staging left: " << e.path();
  // A folder aerom did not write is never replaced.
  const fs::path foreign = dir_ / "notes";
  fs::create_directories(foreign);
  std::ofstream(foreign / "thesis.tex") << "precious\n";
  const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --out " + foreign.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("not an aerom output folder"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(foreign / "thesis.tex"));
  EXPECT_FALSE(fs::exists(foreign / "summary.json"));
  // The root and an empty path are refused at once (--out / used to loop forever).
  for (const auto& [given, why] : std::vector<std::pair<std::string, std::string>>{
           {"/", "/: not a usable output folder (the root"},
           {"//", "//: not a usable output folder (the root"},
           {"''", "the output folder is an empty path"}}) {
    const auto bad = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --out " + given, 60);
    EXPECT_NE(bad.exit_code, 0) << given;
    EXPECT_NE(bad.output.find(why), std::string::npos) << bad.output;
  }
}

TEST_F(CliTest, ConcurrentRunsIntoOneFolderCommitOneAfterAnother) {
  // A staging folder of a killed run is removed by the next run into that --out.
  const std::string traj = write("traj.json", kTraj);
  const fs::path out = dir_ / "sim";
  const fs::path stale = dir_ / ".sim.tmp.4999999";
  fs::create_directories(stale);
  std::ofstream(stale / "summary.json") << "{}\n";
  const std::string cmd = "simulate --robot " + kRobot + " --trajectory " + traj + " --out " + out.string();
  ASSERT_EQ(runAerom(cmd).exit_code, 0);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(dir_ / ".sim.lock"));
  // Four runs at once into a fresh folder (two of them with another integrator): the lock makes
  // them commit in turn, so every run succeeds (without it, two first commits race for the
  // rename into the missing folder) and the folder holds one whole set.
  const fs::path shared = dir_ / "shared";
  std::vector<test::CommandResult> results(4);
  std::vector<std::thread> runs;
  for (int k = 0; k < 4; ++k)
    runs.emplace_back([&, k] {
      results[k] = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --out " + shared.string() +
                            (k % 2 ? " --integrator rk4" : ""));
    });
  for (auto& t : runs) t.join();
  for (const auto& r : results) EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(read(shared / "summary.json"));
  const std::string method = summary["integrator"];
  EXPECT_TRUE(method == "rk4" || method == "cvode-adams") << method;
  EXPECT_TRUE(fs::exists(shared / "trajectory.csv"));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "staging left: " << e.path();
}

TEST_F(CliTest, IntegratorFailureLeavesNoOutput) {
  const std::string traj = write("traj.json", kTraj);
  const fs::path out = dir_ / "out";
  // CVODE runs out of steps: its flag, under the name of the trajectory file.
  const auto r = runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --max-steps 2 --out " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(traj + ": the base-pose integration failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("CV_TOO_MUCH_WORK"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  // A tolerance CVODE would refuse at t = 0 is refused before, naming the setting.
  const auto tight =
      runAerom("simulate --robot " + kRobot + " --trajectory " + traj + " --rtol 1e-30 --atol 1e-30 --out " + out.string());
  EXPECT_NE(tight.exit_code, 0);
  EXPECT_NE(tight.output.find("integrator.rtol: must be in [1e-15, 1)"), std::string::npos) << tight.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliTest, SensitivityWritesLabelledMatrixAndFiniteDifferenceCheck) {
  const fs::path out = dir_ / "sens";
  const auto r = runAerom("sensitivity --robot " + kRobot + " --trajectory " +
                          test::sourcePath("examples/trajectories/case2_quintic.json") + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream m(read(out / "sensitivity.csv"));
  std::string header, row;
  std::getline(m, header);
  EXPECT_EQ(header.substr(0, 20), "output,P1_0,P1_1,P1_");
  int rows = 0;
  while (std::getline(m, row)) ++rows;
  EXPECT_EQ(rows, 7);  // px py pz rx ry rz gamma1
  const auto s = nlohmann::json::parse(read(out / "summary.json"));
  // Differences of smooth maps (RK4 for the pose, CVODE at rtol 1e-12 for Gamma_1, Richardson
  // extrapolated) agree with the CVODES sensitivities to >= 6 significant digits.
  EXPECT_GE(s["min_significant_digits_vs_fd"].get<double>(), 6.0);
  std::istringstream c(read(out / "fd_check.csv"));
  std::getline(c, header);
  EXPECT_EQ(header, "output,parameter,cvodes,finite_difference,abs_diff,rel_diff");
  EXPECT_TRUE(s["check_passed"].get<bool>());
}

TEST_F(CliTest, SensitivitiesDoNotDependOnWhatTheHeapHeld) {
  // CVODES' quadrature sensitivities under Adams (SUNDIALS 6.4) took a history column that was never
  // set after an order change: dGamma_1/dp was whatever the heap held, and with glibc filling each
  // allocation with a byte pattern (MALLOC_PERTURB_) every solve failed its error test at t ~ 0.01 s.
  // Gamma_1 is now a state of the ODE; the results must be the same bytes whatever the fill.
  const std::string traj = test::sourcePath("examples/trajectories/case2_quintic.json");
  for (const std::string wrt : {"control-points", "inertia"}) {
    const auto run = [&](const std::string& name, const char* perturb) {
      if (perturb) setenv("MALLOC_PERTURB_", perturb, 1);
      const auto r = runAerom("sensitivity --robot " + kRobot + " --trajectory " + traj + " --wrt " + wrt + " --out " +
                              (dir_ / name).string());
      unsetenv("MALLOC_PERTURB_");
      EXPECT_EQ(r.exit_code, 0) << wrt << " " << (perturb ? perturb : "-") << ": " << r.output;
      return read(dir_ / name / "sensitivity.csv");
    };
    const std::string plain = run(wrt + "-plain", nullptr);
    ASSERT_FALSE(plain.empty());
    EXPECT_EQ(run(wrt + "-165", "165"), plain) << wrt;
    EXPECT_EQ(run(wrt + "-1", "1"), plain) << wrt;
  }
}

TEST_F(CliTest, SensitivityCheckBelowMinDigitsFailsLoudly) {
  // Mass ratios of 1e22 (tests/data/extreme_mass_ratio.urdf): CVODES and the differences part
  // ways. The check says so with a non-zero exit, naming the worst entry; the files stay for
  // inspection, marked as failed.
  const fs::path out = dir_ / "sens_extreme";
  const std::string args = "sensitivity --robot " + test::sourcePath("tests/data/extreme_mass_ratio.urdf") +
                           " --trajectory " + test::sourcePath("examples/trajectories/case2_quintic.json") +
                           " --wrt inertia --out " + out.string();
  const auto r = runAerom(args);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("sensitivity check failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(worst: "), std::string::npos) << r.output;
  const auto s = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_FALSE(s["check_passed"].get<bool>());
  EXPECT_LT(s["min_significant_digits_vs_fd"].get<double>(), 4.0);
  // With the bar lowered below what it reaches, the same run passes.
  const auto lowered = runAerom(args + " --min-digits 0");
  EXPECT_EQ(lowered.exit_code, 0) << lowered.output;
}

}  // namespace
}  // namespace aerom
