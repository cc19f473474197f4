//! Tests that need a process of their own: they change state the whole process shares (the
//! cancel flag), or their watchdog ends the process on a hang. Such a test, run as usual,
//! starts this test binary again with only itself selected and an environment variable that
//! tells the child to run the body; it fails unless the child ran exactly that one test and
//! passed. The child's output (seeds, counts) is printed as the test's own.

use std::process::Command;

/// Set in the child to the name of the test it is to run.
const CHILD: &str = "JOUNCE_TEST_OWN_PROCESS";

/// `true` in the child: run the test's body here. Elsewhere, run the test named `test` (its
/// path in this binary, e.g. `cancel::a_test`) in a child process, check that it ran alone
/// and passed, and return `false`: the body must not run in the shared process.
pub fn in_own_process(test: &str) -> bool {
    if std::env::var(CHILD).as_deref() == Ok(test) {
        return true;
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let out = Command::new(exe)
        .args([test, "--exact", "--test-threads=1", "--nocapture"])
        .env(CHILD, test)
        .output()
        .expect("the test binary starts again");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    print!("{stdout}");
    eprint!("{stderr}");
    assert!(
        out.status.success(),
        "`{test}` failed in its own process ({})",
        out.status
    );
    // A misspelt name selects no test and passes: the count says the body really ran.
    assert!(
        stdout.contains("test result: ok. 1 passed"),
        "the child process did not run `{test}`:\n{stdout}"
    );
    false
}
