# common/: the maths and the bus glue. Each concept is its own library; LCM is only in bus/.
# In dependency order (a library is defined before the ones that link it).
foreach(sub util model learning lfd observer control bus)
  add_subdirectory(${sub})
endforeach()
