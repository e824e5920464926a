/* Linked into the sanitizer build only (scripts/sanitize): dlclose() that leaves the
 * library loaded. The Vulkan loader unloads the driver (lavapipe, LLVM) and the validation
 * layer at vkDestroyInstance; what they keep allocated until exit is then reported by
 * LeakSanitizer from an "<unknown module>" that no suppression can name. With the
 * libraries still mapped at exit, their frames symbolize and tests/sanitize/lsan.supp
 * suppresses them by library, while leaks from vkpick's own code are still reported. */
int dlclose(void* handle) {
  (void)handle;
  return 0;
}
