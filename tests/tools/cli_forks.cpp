// Runs many popup-book command lines, each in a process of its own forked
// from this one, so that a test can run thousands without paying for loading
// the program (and its libraries) each time: the fuzz test (tests/python/
// test_fuzz.py). Each child is the command line as it is, minus main's signal
// handlers: a crash ends it by a signal, as it would end popup-book.
//
//   popup-book-forks JOBS < lines
//
// Each input line is one command line, its arguments separated by tabs, the
// first naming a file for the command's stderr. For each line, in order, it
// prints "exit N" or "signal N" (or "timeout" after 60 s, the child killed).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

int popup_book_main(int argc, char** argv);

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> parts;
  std::stringstream in(line);
  std::string part;
  while (std::getline(in, part, '\t')) parts.push_back(part);
  return parts;
}

[[noreturn]] void child(const std::vector<std::string>& args) {
  const int err = ::open(args[0].c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int null = ::open("/dev/null", O_WRONLY);
  ::dup2(null, STDOUT_FILENO);
  ::dup2(err, STDERR_FILENO);
  alarm(60);  // a hang ends as SIGALRM
  std::vector<char*> argv;
  std::string program = "popup-book";
  argv.push_back(program.data());
  std::vector<std::string> rest(args.begin() + 1, args.end());
  for (std::string& a : rest) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int code = popup_book_main(static_cast<int>(argv.size()) - 1, argv.data());
  std::fflush(nullptr);
  std::cout.flush();
  std::cerr.flush();
  ::_exit(code);
}

}  // namespace

int main(int argc, char** argv) {
  const int jobs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 2;
  std::vector<std::vector<std::string>> lines;
  for (std::string line; std::getline(std::cin, line);)
    if (!line.empty()) lines.push_back(split(line));
  std::vector<std::string> results(lines.size());
  std::map<pid_t, size_t> running;
  size_t next = 0;
  while (next < lines.size() || !running.empty()) {
    while (next < lines.size() && static_cast<int>(running.size()) < jobs) {
      const pid_t pid = fork();
      if (pid == 0) child(lines[next]);
      if (pid < 0) {
        std::perror("fork");
        return 1;
      }
      running[pid] = next++;
    }
    int status = 0;
    const pid_t done = ::wait(&status);
    if (done < 0) break;
    const size_t index = running.at(done);
    running.erase(done);
    if (WIFSIGNALED(status))
      results[index] = WTERMSIG(status) == SIGALRM ? "timeout" : "signal " + std::to_string(WTERMSIG(status));
    else
      results[index] = "exit " + std::to_string(WEXITSTATUS(status));
  }
  for (const std::string& r : results) std::cout << r << "\n";
  return 0;
}
