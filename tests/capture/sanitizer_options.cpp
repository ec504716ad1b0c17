// Under the sanitizer build only: libgphoto2's drivers leak on load (see lsan.supp); the
// stacks through its dlopened modules are only complete with slow unwinding.
extern "C" const char* __asan_default_options() { return "fast_unwind_on_malloc=0"; }
extern "C" const char* __lsan_default_suppressions() {
  return "leak:gp_port_info_list_load\nleak:gp_abilities_list_load\nleak:gp_camera_init\nleak:gp_abilities_list_detect\nleak:libltdl.so\n";
}
