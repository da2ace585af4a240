#include "formsim/core/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace formsim {

std::string ProcessResult::describe() const {
  if (!started) return "could not be started: " + error;
  if (signal != 0) return "killed by signal " + std::to_string(signal);
  return "exit " + std::to_string(exit_code);
}

ProcessResult runProcess(const std::vector<std::string>& argv,
                         const ProcessOptions& opt) {
  ProcessResult r;
  if (argv.empty()) {
    r.error = "no program given";
    return r;
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  int out[2], err[2];
  if (pipe2(out, O_CLOEXEC) != 0) {
    r.error = std::strerror(errno);
    return r;
  }
  // A second pipe reports exec's errno (closed by a successful exec).
  if (pipe2(err, O_CLOEXEC) != 0) {
    r.error = std::strerror(errno);
    close(out[0]);
    close(out[1]);
    return r;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    r.error = std::strerror(errno);
    for (int fd : {out[0], out[1], err[0], err[1]}) close(fd);
    return r;
  }
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec. SIGPIPE back to its
    // default (the apps ignore it; an ignored signal stays ignored across
    // exec).
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(SIGPIPE, &dfl, nullptr);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    int e = 0;
    const auto redirect = [&e, &out](const std::string& file, int fd) {
      if (file.empty()) {
        dup2(out[1], fd);
        return;
      }
      const int f = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (f < 0) {
        e = errno;
        return;
      }
      dup2(f, fd);
      close(f);
    };
    redirect(opt.stdout_file, 1);
    redirect(opt.stderr_file, 2);
    if (e == 0 && !opt.cwd.empty() && chdir(opt.cwd.c_str()) != 0) e = errno;
    if (e == 0) {
      execvp(args[0], args.data());
      e = errno;
    }
    const ssize_t w = write(err[1], &e, sizeof e);
    (void)w;
    _exit(127);
  }
  close(out[1]);
  close(err[1]);
  char buf[4096];
  for (;;) {
    const ssize_t n = read(out[0], buf, sizeof buf);
    if (n > 0) {
      if (r.output.size() < 65536)
        r.output.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  close(out[0]);
  int child_errno = 0;
  ssize_t n;
  do {
    n = read(err[0], &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  close(err[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    r.error = std::string(std::strerror(child_errno)) + " (" + argv[0] + ")";
    return r;
  }
  r.started = true;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  return r;
}

bool programOnPath(const std::string& program) {
  if (program.empty()) return false;
  const auto runnable = [](const std::string& f) {
    struct stat st;
    return ::stat(f.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
           ::access(f.c_str(), X_OK) == 0;
  };
  if (program.find('/') != std::string::npos) return runnable(program);
  const char* env = std::getenv("PATH");
  const std::string path = env ? env : "/bin:/usr/bin";
  for (std::size_t a = 0; a <= path.size();) {
    const std::size_t b = std::min(path.find(':', a), path.size());
    const std::string dir = path.substr(a, b - a);
    if (runnable((dir.empty() ? std::string(".") : dir) + "/" + program))
      return true;
    a = b + 1;
  }
  return false;
}

std::string gnuplotQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "''";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      q += '?';
    else
      q += c;
  }
  return q + "'";
}

std::string gnuplotLabel(const std::string& s) {
  std::string e;
  for (char c : s) {
    if (c == '_' || c == '^' || c == '{' || c == '}' || c == '@' || c == '&' ||
        c == '~' || c == '\\')
      e += '\\';
    e += c;
  }
  return gnuplotQuote(e);
}

}  // namespace formsim
