// One rtfgo-server process for the end-to-end tests: the executable next to
// the test binary, started on loopback with the given flags, its port read
// back from its "listening" line; SIGKILLed when destroyed if still running,
// and by the kernel if the test process dies first (PR_SET_PDEATHSIG), so a
// crashed test leaves no server behind.
// Header-only; include as "tests/support/server_process.h".
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace rtfgo::test {

// The directory of the running test binary (the build dir: rtfgo-server is there).
inline std::string binaryDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string self(buf, static_cast<std::size_t>(n));
  return self.substr(0, self.rfind('/'));
}

class ServerProcess {
 public:
  // port 0 = any free port. `flags` after --http-port, e.g. {"--store", uri}.
  // `log`: a file for the server's stderr (its JSON log lines); "" = the test's.
  ServerProcess(const std::vector<std::string>& flags, int port, const std::string& log = "") {
    const std::string bin = binaryDir() + "/rtfgo-server";
    std::vector<std::string> argv = {bin, "--http-port", std::to_string(port)};
    argv.insert(argv.end(), flags.begin(), flags.end());
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    int out[2];
    if (access(bin.c_str(), X_OK) != 0 || pipe(out) != 0) return;
    launched_ = std::chrono::steady_clock::now();
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      if (!log.empty()) {
        const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0) dup2(fd, STDERR_FILENO);
      }
      if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) _exit(125);
      execv(args[0], args.data());
      _exit(127);
    }
    close(out[1]);
    // Bounded: the server writes the line once it listens, or exits (EOF).
    FILE* f = fdopen(out[0], "r");
    char line[256] = {0};
    if (f != nullptr && fgets(line, sizeof line, f) != nullptr) {
      std::sscanf(line, "listening http://127.0.0.1:%d", &port_);
    }
    if (f != nullptr) fclose(f);
    serving_ = std::chrono::steady_clock::now();
  }
  ~ServerProcess() { stop(SIGKILL); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::chrono::steady_clock::time_point launched() const { return launched_; }
  // Launch to listening (the store's replay included), s.
  double startupS() const { return std::chrono::duration<double>(serving_ - launched_).count(); }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  // The process has not exited (nor been reaped).
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      exit_status_ = status;
      return false;
    }
    return true;
  }
  // Sends sig and waits for the exit (at most 10 s, then SIGKILL); the exit status.
  int stop(int sig) {
    if (pid_ <= 0) return exit_status_;
    kill(pid_, sig);
    int status = 0;
    for (int i = 0; i < 1000; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        exit_status_ = status;
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    exit_status_ = status;
    return status;
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_status_ = -1;
  std::chrono::steady_clock::time_point launched_, serving_;
};

}  // namespace rtfgo::test
