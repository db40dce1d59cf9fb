// Compiled into every program that links rwhe::plugins (the target's
// INTERFACE_SOURCES; installed as share/rwhe/link_builtin_plugins.cc). It
// refers to a symbol of librwhe_plugins so that the linker records the
// library as needed even under --as-needed, which drops a library no object
// refers to: the program calls none of its functions, it only needs the
// plugins' self-registration when the library loads.
extern "C" {
extern const int rwhe_builtin_plugins_anchor;
__attribute__((used)) static const int* const rwhe_builtin_plugins_kept =
    &rwhe_builtin_plugins_anchor;
}
