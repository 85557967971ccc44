// BML over a real ActiveMQ broker (Debian's activemq, 5.17): the test starts a private broker
// with only a STOMP connector on a free port, runs the real vagusd with --stomp, and uses
// Debian's python3-stomp (examples/activemq/send_bml.py) as an independent client that sends
// BML on the request topic and reads every feedback element from the feedback topic. vagusd
// starts before the broker (absent: retried), and the broker is stopped and started again
// (dropped out: retried) while vagusd runs. Skips, saying why, without Java, ActiveMQ or
// python3-stomp.
#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio.hpp>

#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// How long a JVM may take to bring the broker up on this machine, and a feedback round.
constexpr double kBrokerStartSeconds = 90.0;
constexpr double kConnectSeconds = 60.0;  // covers vagusd's backoff (at most 30 s)

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::size_t count_of(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

// A program on PATH, or "".
std::string on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream s(path ? path : "");
  for (std::string dir; std::getline(s, dir, ':');) {
    fs::path p = fs::path(dir) / name;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

std::string java_binary() {
  if (const char* home = std::getenv("JAVA_HOME"); home && *home) {
    fs::path p = fs::path(home) / "bin" / "java";
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return on_path("java");
}

std::string activemq_home() {
  const char* env = std::getenv("VAGUS_ACTIVEMQ_HOME");
  return env && *env ? env : "/usr/share/activemq";
}

// Debian's python3-stomp is installed for the system Python.
std::string python_with_stomp() {
  for (std::string py : {std::string("/usr/bin/python3"), on_path("python3")}) {
    if (py.empty() || ::access(py.c_str(), X_OK) != 0) continue;
    std::string cmd = py + " -c 'import stomp' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return {};
}

// A child process with stdout and stderr in a log file, killed (SIGTERM, then SIGKILL) when
// it goes out of scope: no JVM outlives the test.
class Child {
 public:
  Child(std::vector<std::string> argv, fs::path log) : log_(std::move(log)) {
    pid_ = ::fork();
    if (pid_ == 0) {
      int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::close(fd);
      }
      ::setpgid(0, 0);  // its own group: the JVM's helpers go with it
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
  }
  ~Child() { stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  void stop() {
    if (pid_ <= 0) return;
    ::kill(-pid_, SIGTERM);
    ::kill(pid_, SIGTERM);
    if (wait(10.0) < -1) {
      ::kill(-pid_, SIGKILL);
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    pid_ = -1;
  }
  bool running() {
    int status = 0;
    if (pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) pid_ = -1;
    return pid_ > 0;
  }
  // Exit status, -1 on a signal, -2 on timeout.
  int wait(double seconds) {
    auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -2;
  }
  std::string log() const { return read_file(log_); }
  bool wait_log(const std::string& needle, std::size_t times, double seconds) const {
    auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      if (count_of(log(), needle) >= times) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

 private:
  fs::path log_;
  pid_t pid_ = -1;
};

std::uint16_t free_port() {
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor a(io, {boost::asio::ip::make_address("127.0.0.1"), 0});
  return a.local_endpoint().port();
}

bool port_open(std::uint16_t port) {
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket s(io);
  boost::system::error_code ec;
  s.connect({boost::asio::ip::make_address("127.0.0.1"), port}, ec);
  return !ec;
}

// A private ActiveMQ: only a STOMP connector on `port` (no OpenWire on 61616, no web
// console, no JMX), nothing persisted, its data in `dir`.
class Broker {
 public:
  Broker(const fs::path& dir, std::uint16_t port, const std::string& java, int generation) {
    fs::create_directories(dir / "conf");
    fs::create_directories(dir / "data");
    std::ofstream(dir / "conf" / "activemq.xml")
        << "<beans xmlns=\"http://www.springframework.org/schema/beans\"\n"
           "  xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
           "  xsi:schemaLocation=\"http://www.springframework.org/schema/beans "
           "http://www.springframework.org/schema/beans/spring-beans-2.0.xsd "
           "http://activemq.apache.org/schema/core "
           "http://activemq.apache.org/schema/core/activemq-core.xsd\">\n"
           "  <broker xmlns=\"http://activemq.apache.org/schema/core\" useJmx=\"false\"\n"
           "          persistent=\"false\" brokerName=\"vagus-test\" schedulerSupport=\"false\"\n"
           "          dataDirectory=\""
        << (dir / "data").string()
        << "\">\n"
           "    <transportConnectors>\n"
           "      <transportConnector name=\"stomp\" uri=\"stomp://127.0.0.1:"
        << port
        << "\"/>\n"
           "    </transportConnectors>\n"
           "  </broker>\n"
           "</beans>\n";
    const std::string home = activemq_home();
    child_ = std::make_unique<Child>(
        std::vector<std::string>{java, "-Xms64m", "-Xmx256m",
                                 "-Dactivemq.classpath=" + (dir / "conf").string(),
                                 "-Dactivemq.home=" + home, "-Dactivemq.base=" + dir.string(),
                                 "-Dactivemq.conf=" + (dir / "conf").string(),
                                 "-Dactivemq.data=" + (dir / "data").string(), "-jar",
                                 home + "/bin/activemq.jar", "start",
                                 "xbean:file:" + (dir / "conf" / "activemq.xml").string()},
        dir / ("broker-" + std::to_string(generation) + ".log"));
    auto until = Clock::now() + std::chrono::duration<double>(kBrokerStartSeconds);
    while (Clock::now() < until && !port_open(port) && child_->running())
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    up_ = port_open(port);
  }
  bool up() const { return up_; }
  std::string log() const { return child_->log(); }
  void stop() { child_->stop(); }

 private:
  std::unique_ptr<Child> child_;
  bool up_ = false;
};

struct Sent {
  int rc;
  std::string output;
};

Sent send_bml(const std::string& python, const fs::path& dir, std::uint16_t port,
              std::vector<std::string> args, int run) {
  std::vector<std::string> argv = {python, std::string(VAGUS_EXAMPLES_DIR) + "/activemq/send_bml.py",
                                   "--broker", "127.0.0.1:" + std::to_string(port),
                                   "--timeout", "30"};
  argv.insert(argv.end(), args.begin(), args.end());
  fs::path log = dir / ("client-" + std::to_string(run) + ".log");
  Child c(argv, log);
  int rc = c.wait(60.0);
  return {rc, read_file(log)};
}

TEST(Broker, BmlOverActiveMqFromAnIndependentClientThroughAbsenceAndDropOut) {
  const std::string java = java_binary();
  if (java.empty()) GTEST_SKIP() << "no Java (default-jre-headless): the broker cannot run";
  if (!fs::exists(activemq_home() + "/bin/activemq.jar"))
    GTEST_SKIP() << "no ActiveMQ at " << activemq_home() << " (Debian's activemq)";
  const std::string python = python_with_stomp();
  if (python.empty()) GTEST_SKIP() << "no python3-stomp: no independent client";

  const fs::path dir = vagus::test::unique_temp_dir("vagus-broker");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::uint16_t port = free_port();

  // vagusd first: the broker is absent, and vagusd serves on and retries.
  fs::path bml = dir / "mixed.bml";
  std::ofstream(bml) << "<?vagus status?>\n"
                        "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"viaBroker\">"
                        "<wait id=\"w\" start=\"0\" end=\"0.2\"/></bml>\n";
  Child vagusd({VAGUSD_PATH, "--no-render", "--no-http", "--bml-port", "0", "--stomp",
                "127.0.0.1:" + std::to_string(port)},
               dir / "vagusd.log");
  ASSERT_TRUE(vagusd.wait_log("retrying in", 2, 20.0)) << vagusd.log();
  EXPECT_NE(vagusd.log().find("bml-port="), std::string::npos) << vagusd.log();

  {
    Broker broker(dir, port, java, 1);
    ASSERT_TRUE(broker.up()) << broker.log();
    ASSERT_TRUE(vagusd.wait_log("stomp: subscribed to /topic/asap.bml.request", 1,
                                kConnectSeconds))
        << vagusd.log();

    Sent a = send_bml(python, dir, port,
                      {std::string(VAGUS_EXAMPLES_DIR) + "/nod.bml", bml.string()}, 1);
    EXPECT_EQ(a.rc, 0) << a.output;
    EXPECT_NE(a.output.find("id=\"nod1:start\""), std::string::npos) << a.output;
    EXPECT_NE(a.output.find("id=\"nod1:h1:stroke\""), std::string::npos) << a.output;
    EXPECT_NE(a.output.find("id=\"nod1:end\""), std::string::npos) << a.output;
    EXPECT_NE(a.output.find("id=\"viaBroker:end\""), std::string::npos) << a.output;
    // Untrusted: the instruction is refused, the document beside it performed.
    EXPECT_NE(a.output.find("instruction refused"), std::string::npos) << a.output;
    EXPECT_EQ(a.output.find("<?vagus status"), std::string::npos) << a.output;

    // The Virtual Human Toolkit's form, BML inside <act>, on the request topic.
    Sent v = send_bml(python, dir, port,
                      {"--vrspeak", "Brad", std::string(VAGUS_EXAMPLES_DIR) + "/nod.bml"}, 2);
    EXPECT_EQ(v.rc, 0) << v.output;
    EXPECT_NE(v.output.find("id=\"nod1:end\""), std::string::npos) << v.output;
    broker.stop();
  }
  // The broker dropped out: logged and retried; TCP is still served meanwhile.
  ASSERT_TRUE(vagusd.wait_log("retrying in", 3, 20.0)) << vagusd.log();
  {
    Broker broker(dir, port, java, 2);
    ASSERT_TRUE(broker.up()) << broker.log();
    ASSERT_TRUE(vagusd.wait_log("stomp: subscribed to", 2, kConnectSeconds)) << vagusd.log();
    Sent b = send_bml(python, dir, port, {std::string(VAGUS_EXAMPLES_DIR) + "/nod.bml"}, 3);
    EXPECT_EQ(b.rc, 0) << b.output;
    EXPECT_NE(b.output.find("id=\"nod1:end\""), std::string::npos) << b.output;
  }
  vagusd.stop();
  fs::remove_all(dir);
}

}  // namespace
