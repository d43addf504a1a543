// A private PostgreSQL cluster for one test process: initdb in a temporary
// directory, the postmaster started as a child of the test with no TCP
// listener (Unix socket in its own directory only), stopped and removed when
// the object is destroyed. The postmaster gets SIGQUIT (immediate shutdown)
// if the test thread that started it dies (PR_SET_PDEATHSIG), so a crashed or
// killed test leaves no server behind.
//
// initdb and postgres refuse to run as root: as root (CI) they run as the
// `postgres` system user (Debian's postgresql package creates it), the
// directories chowned to it. Binaries: $RTFGO_PG_BINDIR, else the newest
// /usr/lib/postgresql/<version>/bin. Missing binaries make the tests skip
// (RTFGO_REQUIRE_PG); any other failure to start the cluster fails them.
// Header-only; include as "tests/support/pg_cluster.h".
#pragma once

#include <dirent.h>
#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace rtfgo::test {

class PgCluster {
 public:
  // Creates and starts the cluster; error() says why if it could not.
  PgCluster() {
    bindir_ = findBinDir();
    if (bindir_.empty()) {
      binaries_missing_ = true;
      error_ =
          "PostgreSQL server binaries not found (no initdb in $RTFGO_PG_BINDIR or /usr/lib/postgresql/*/bin): "
          "install the Debian package postgresql";
      return;
    }
    if (::geteuid() == 0) {
      const passwd* pw = ::getpwnam("postgres");
      if (pw == nullptr) {
        error_ = "running as root and there is no 'postgres' user to run initdb/postgres as";
        return;
      }
      uid_ = pw->pw_uid;
      gid_ = pw->pw_gid;
    }
    // Short: a Unix socket path has ~107 bytes.
    char tmpl[] = "/tmp/rtfgo_pg_XXXXXX";
    if (::mkdtemp(tmpl) == nullptr) {
      error_ = "mkdtemp failed";
      return;
    }
    root_ = tmpl;
    data_ = root_ + "/data";
    socket_dir_ = root_ + "/sock";
    ::mkdir(socket_dir_.c_str(), 0700);
    if (uid_ != 0 && (::chown(root_.c_str(), uid_, gid_) != 0 || ::chown(socket_dir_.c_str(), uid_, gid_) != 0)) {
      error_ = "cannot chown " + root_ + " to postgres";
      return;
    }
    port_ = 15432 + static_cast<int>(::getpid() % 20000);  // names the socket file only (no TCP)
    const int rc = runAndWait({bindir_ + "/initdb", "-D", data_, "-U", "postgres", "-A", "trust", "-E", "UTF8",
                               "--no-sync", "--no-instructions"},
                              root_ + "/initdb.log", 120.0);
    if (rc != 0) {
      error_ = "initdb failed (exit " + std::to_string(rc) + "), see " + root_ + "/initdb.log: " + tail("initdb.log");
      return;
    }
    if (!start()) return;
  }
  ~PgCluster() {
    stop(SIGQUIT);
    if (!root_.empty()) (void)std::system(("rm -rf '" + root_ + "'").c_str());
  }
  PgCluster(const PgCluster&) = delete;
  PgCluster& operator=(const PgCluster&) = delete;

  const std::string& error() const { return error_; }
  // No PostgreSQL server binaries on this machine (the only reason to skip).
  bool binariesMissing() const { return binaries_missing_; }
  bool running() const { return pid_ > 0; }

  // Starts the postmaster (again) on the same data dir and socket; waits until
  // it accepts connections (at most 60 s).
  bool start() {
    // After an immediate stop the old backends may hold the shared memory for
    // a moment ("pre-existing shared memory block is still in use"): retried.
    for (int attempt = 0; attempt < 20; ++attempt) {
      if (startOnce()) return true;
      if (error_.find("still in use") == std::string::npos) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    return false;
  }

  bool startOnce() {
    if (pid_ > 0) return true;
    error_.clear();
    const std::string log = root_ + "/postgres.log";
    // fsync=off: the tests crash processes (rtfgo-server, the postmaster),
    // never the machine, so a COMMIT that reached the kernel is as durable
    // as one on the disk - and a disk flush per batch would make the
    // end-to-end streams several times slower.
    pid_ = spawn({bindir_ + "/postgres", "-D", data_, "-k", socket_dir_, "-p", std::to_string(port_), "-c",
                  "listen_addresses=", "-c", "max_connections=50", "-c", "fsync=off"},
                 log, /*die_with_parent=*/true);
    if (pid_ <= 0) {
      error_ = "cannot start postgres";
      return false;
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        error_ = "postgres exited at start: " + tail("postgres.log");
        return false;
      }
      if (runAndWait({bindir_ + "/pg_isready", "-q", "-h", socket_dir_, "-p", std::to_string(port_)}, "", 10.0,
                     /*as_postgres=*/false) == 0) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    error_ = "postgres not ready within 60 s: " + tail("postgres.log");
    stop(SIGQUIT);
    return false;
  }

  // SIGINT = fast shutdown (clients disconnected, checkpoint), SIGQUIT =
  // immediate (as a crash: WAL replay at the next start). Waits (<= 30 s, then SIGKILL).
  void stop(int sig = SIGINT) {
    if (pid_ <= 0) return;
    ::kill(pid_, sig);
    int status = 0;
    for (int i = 0; i < 3000; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  // libpq key=value conninfo and URI of database `db` over the Unix socket.
  std::string conninfo(const std::string& db = "postgres") const {
    return "host=" + socket_dir_ + " port=" + std::to_string(port_) + " dbname=" + db + " user=postgres";
  }
  std::string uri(const std::string& db = "postgres") const {
    return "postgresql:///" + db + "?host=" + socket_dir_ + "&port=" + std::to_string(port_) + "&user=postgres";
  }

  // Runs SQL through psql on database `db`; its output (-At: unaligned, tuples
  // only), or "ERROR: ..." with *ok = false.
  std::string psql(const std::string& sql, const std::string& db = "postgres", bool* ok = nullptr) const {
    const std::string file = root_ + "/psql.sql", out = root_ + "/psql.out";
    std::ofstream(file) << sql << "\n";
    const int rc = runAndWait({bindir_ + "/psql", "-X", "-q", "-At", "-v", "ON_ERROR_STOP=1", "-h", socket_dir_, "-p",
                               std::to_string(port_), "-U", "postgres", "-d", db, "-f", file},
                              out, 60.0, /*as_postgres=*/false);
    if (ok != nullptr) *ok = rc == 0;
    std::ifstream in(out);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    while (!text.empty() && text.back() == '\n') text.pop_back();
    return rc == 0 ? text : "ERROR: " + text;
  }

  // A new empty database (each test its own).
  bool createDatabase(const std::string& name) {
    bool ok = false;
    psql("CREATE DATABASE " + name, "postgres", &ok);
    return ok;
  }

 private:
  static std::string findBinDir() {
    if (const char* e = std::getenv("RTFGO_PG_BINDIR"); e != nullptr && *e != '\0') {
      return ::access((std::string(e) + "/initdb").c_str(), X_OK) == 0 ? e : "";
    }
    std::string best;
    int best_version = -1;
    if (DIR* d = ::opendir("/usr/lib/postgresql"); d != nullptr) {
      while (const dirent* ent = ::readdir(d)) {
        const int v = std::atoi(ent->d_name);
        const std::string bin = std::string("/usr/lib/postgresql/") + ent->d_name + "/bin";
        if (v > best_version && ::access((bin + "/initdb").c_str(), X_OK) == 0 &&
            ::access((bin + "/postgres").c_str(), X_OK) == 0) {
          best = bin;
          best_version = v;
        }
      }
      ::closedir(d);
    }
    return best;
  }

  // fork + exec argv with stdout/stderr to `log` ("" = /dev/null), as the
  // postgres user when running as root.
  pid_t spawn(const std::vector<std::string>& argv, const std::string& log, bool die_with_parent,
              bool as_postgres = true) const {
    // Everything allocated before the fork: the child of a threaded test
    // calls only async-signal-safe functions until exec.
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const std::string log_path = log.empty() ? "/dev/null" : log;
    const bool switch_user = uid_ != 0 && as_postgres;
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid != 0) return pid;
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      if (switch_user && !log.empty() && ::fchown(fd, uid_, gid_) != 0) _exit(126);
    }
    if (switch_user && (::setgroups(0, nullptr) != 0 || ::setgid(gid_) != 0 || ::setuid(uid_) != 0)) _exit(126);
    // After the uid change (which clears it): the postmaster follows the test out.
    if (die_with_parent && (::prctl(PR_SET_PDEATHSIG, SIGQUIT) != 0 || ::getppid() != parent)) _exit(125);
    if (::chdir(root_.c_str()) != 0) _exit(126);
    ::execv(args[0], args.data());
    _exit(127);
  }

  // Exit code, or -1 after `timeout_s` (the child is killed).
  int runAndWait(const std::vector<std::string>& argv, const std::string& log, double timeout_s,
                 bool as_postgres = true) const {
    const pid_t pid = spawn(argv, log, /*die_with_parent=*/true, as_postgres);
    if (pid < 0) return -1;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (::waitpid(pid, &status, WNOHANG) != pid) {
      if (std::chrono::steady_clock::now() > end) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string tail(const std::string& name) const {
    std::ifstream in(root_ + "/" + name);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return text.size() > 2000 ? text.substr(text.size() - 2000) : text;
  }

  std::string bindir_, root_, data_, socket_dir_, error_;
  uid_t uid_ = 0;  // the postgres user's when running as root; 0 = run as ourselves
  gid_t gid_ = 0;
  int port_ = 0;
  pid_t pid_ = -1;
  bool binaries_missing_ = false;
};

}  // namespace rtfgo::test

// In a test body: skips when the PostgreSQL binaries are absent, fails when
// the cluster could not be started for any other reason.
#define RTFGO_REQUIRE_PG(cluster)                                                      \
  do {                                                                                 \
    if ((cluster).binariesMissing()) GTEST_SKIP() << "skipped: " << (cluster).error(); \
    ASSERT_TRUE((cluster).error().empty()) << (cluster).error();                       \
  } while (0)
