// Forked child processes for the tests that need several DDS participants with their own
// configurations (one per process): the transport and security multiprocess tests.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>

#include "presight/util/status.h"

namespace presight::testing {

// A DDS domain for this test process, so that tests running at the same time do not meet.
inline uint32_t TestDomain() {
  return static_cast<uint32_t>(getpid() % 200 + 20);
}

// A forked child running `body`, exiting with its return value. A child not joined (the test gave
// up early) is killed when this goes out of scope.
class Child {
 public:
  explicit Child(const std::function<int()>& body) {
    std::fflush(nullptr);
    pid_ = fork();
    PRESIGHT_CHECK(pid_ >= 0, "fork failed");
    if (pid_ == 0) _exit(body());
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  // Whether the child has exited (its status is kept for Join).
  bool Exited() {
    if (exited_) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return false;
    exited_ = true;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return true;
  }
  // The child's exit status (-1 when it did not exit normally).
  int Join() {
    if (!exited_) {
      int status = 0;
      status_ = waitpid(pid_, &status, 0) == pid_ && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      exited_ = true;
    }
    pid_ = 0;
    return status_;
  }

 private:
  pid_t pid_ = 0;
  bool exited_ = false;
  int status_ = -1;
};

// In a child: prints the error and returns `code` (the child's exit status).
inline int Fail(int code, const Error& error) {
  std::fprintf(stderr, "child: %s\n", error.message().c_str());
  return code;
}

}  // namespace presight::testing
