// The worker's system-call filter (see seccomp.hpp): a classic BPF program over seccomp_data,
// checked once per system call by the kernel. Refusals return EPERM, so the student's code sees
// a failed call (an error message), never a killed worker, except on a foreign architecture.
#include "grader/sandbox/seccomp.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <vector>

#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>

namespace osclab::grader {

namespace {

#if defined(__x86_64__)
constexpr std::uint32_t kAuditArch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
constexpr std::uint32_t kAuditArch = AUDIT_ARCH_AARCH64;
#else
constexpr std::uint32_t kAuditArch = 0;  // no filter on other architectures (docs/sandbox.md)
#endif

constexpr std::uint32_t kDeny = SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA);
constexpr std::uint32_t kNoSys = SECCOMP_RET_ERRNO | (ENOSYS & SECCOMP_RET_DATA);
constexpr std::uint32_t kWriteFlags = O_WRONLY | O_RDWR | O_CREAT | O_TRUNC | O_APPEND;

// Refused outright: creating processes, writing another's memory, and every call that changes
// a file system; sockets; io_uring, whose operations bypass seccomp.
const int kDenied[] = {
#ifdef __NR_fork
    __NR_fork,
#endif
#ifdef __NR_vfork
    __NR_vfork,
#endif
    __NR_execve, __NR_execveat, __NR_ptrace, __NR_process_vm_writev,
#ifdef __NR_creat
    __NR_creat,
#endif
#ifdef __NR_unlink
    __NR_unlink,
#endif
#ifdef __NR_rename
    __NR_rename,
#endif
#ifdef __NR_mkdir
    __NR_mkdir,
#endif
#ifdef __NR_rmdir
    __NR_rmdir,
#endif
#ifdef __NR_link
    __NR_link,
#endif
#ifdef __NR_symlink
    __NR_symlink,
#endif
#ifdef __NR_chmod
    __NR_chmod,
#endif
#ifdef __NR_chown
    __NR_chown,
#endif
#ifdef __NR_mknod
    __NR_mknod,
#endif
    __NR_unlinkat, __NR_renameat, __NR_renameat2, __NR_mkdirat, __NR_linkat, __NR_symlinkat,
    __NR_mknodat, __NR_truncate, __NR_fchmodat, __NR_fchownat, __NR_mount, __NR_umount2,
    __NR_socket, __NR_io_uring_setup, __NR_io_uring_enter, __NR_io_uring_register};

/// A BPF program being written, one instruction at a time.
struct Bpf {
  std::vector<sock_filter> prog;
  void stmt(std::uint16_t code, std::uint32_t k) { prog.push_back(BPF_STMT(code, k)); }
  void jump(std::uint16_t code, std::uint32_t k, std::uint8_t jt, std::uint8_t jf) {
    prog.push_back(BPF_JUMP(code, k, jt, jf));
  }
  void load(std::uint32_t offset) { stmt(BPF_LD | BPF_W | BPF_ABS, offset); }
  void ret(std::uint32_t action) { stmt(BPF_RET | BPF_K, action); }
  /// Skips the next `skip` instructions unless the loaded system call number is `nr`.
  void ifSyscall(int nr, std::uint8_t skip) { jump(BPF_JMP | BPF_JEQ | BPF_K, static_cast<std::uint32_t>(nr), 0, skip); }
};

/// A system call of another architecture (its numbers mean other calls) kills the process.
void killForeignArchitecture(Bpf& b) {
  b.load(offsetof(seccomp_data, arch));
  b.jump(BPF_JMP | BPF_JEQ | BPF_K, kAuditArch, 1, 0);
  b.ret(SECCOMP_RET_KILL_PROCESS);
}

void denyListed(Bpf& b) {
  for (int nr : kDenied) {
    b.ifSyscall(nr, 1);
    b.ret(kDeny);
  }
}

// clone3's flags and openat2's open flags live in memory seccomp cannot read: ENOSYS makes
// glibc fall back to clone and openat, which the rules below can judge.
void refuseUnreadableArguments(Bpf& b) {
  b.ifSyscall(__NR_clone3, 1);
  b.ret(kNoSys);
  b.ifSyscall(__NR_openat2, 1);
  b.ret(kNoSys);
}

// clone: threads only (the first argument is the flags on x86_64 and aarch64).
void allowOnlyThreads(Bpf& b) {
  b.ifSyscall(__NR_clone, 4);
  b.load(offsetof(seccomp_data, args[0]));
  b.jump(BPF_JMP | BPF_JSET | BPF_K, CLONE_THREAD, 0, 1);
  b.ret(SECCOMP_RET_ALLOW);
  b.ret(kDeny);
}

// An open whose flags (at `flagsOffset` in seccomp_data) ask for no writing goes through.
void allowReadOnlyOpen(Bpf& b, int nr, std::uint32_t flagsOffset) {
  b.ifSyscall(nr, 4);
  b.load(flagsOffset);
  b.jump(BPF_JMP | BPF_JSET | BPF_K, kWriteFlags, 0, 1);
  b.ret(kDeny);
  b.ret(SECCOMP_RET_ALLOW);
}

}  // namespace

bool installSeccompFilter() {
  if (kAuditArch == 0) return false;
  Bpf b;
  killForeignArchitecture(b);
  b.load(offsetof(seccomp_data, nr));
  denyListed(b);
  refuseUnreadableArguments(b);
  allowOnlyThreads(b);
  allowReadOnlyOpen(b, __NR_openat, offsetof(seccomp_data, args[2]));  // openat(dirfd, path, flags)
#ifdef __NR_open
  allowReadOnlyOpen(b, __NR_open, offsetof(seccomp_data, args[1]));  // open(path, flags)
#endif
  b.ret(SECCOMP_RET_ALLOW);

  sock_fprog fprog{static_cast<unsigned short>(b.prog.size()), b.prog.data()};
  return ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &fprog) == 0;
}

}  // namespace osclab::grader
