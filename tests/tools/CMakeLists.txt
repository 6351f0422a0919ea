# Command-line behaviour of cocarry-model: JSON out, clear errors, non-zero exit on bad input.
set(q0 "0,0,0,0,0,44,0,101,0,-55,0")
add_test(NAME model_cli.fk_at_q0 COMMAND $<TARGET_FILE:cocarry-model> fk --q ${q0} --deg)
set_tests_properties(model_cli.fk_at_q0 PROPERTIES PASS_REGULAR_EXPRESSION "0\\.6400[0-9]*,[^]]*-0\\.0248[0-9]*,[^]]*0\\.3299")
add_test(NAME model_cli.capability_at_q0 COMMAND $<TARGET_FILE:cocarry-model> capability --q ${q0} --deg --payload 1)
set_tests_properties(model_cli.capability_at_q0 PROPERTIES PASS_REGULAR_EXPRESSION "\"sigma1\": 1\\.416")
add_test(NAME model_cli.gravity_payload COMMAND $<TARGET_FILE:cocarry-model> gravity --q ${q0} --deg --payload 1)
set_tests_properties(model_cli.gravity_payload PROPERTIES PASS_REGULAR_EXPRESSION "tau_Nm")
add_test(NAME model_cli.jacobian COMMAND $<TARGET_FILE:cocarry-model> jacobian --q ${q0} --deg)
set_tests_properties(model_cli.jacobian PROPERTIES PASS_REGULAR_EXPRESSION "\"J\"")
foreach(case "wrong_count;1,2,3;expected 11 values, got 3"
              "not_a_number;0,0,0,0,0,a,0,0,0,0,0;'a' is not a number"
              "nan;0,0,0,0,0,nan,0,0,0,0,0;not a finite number")
  list(GET case 0 name)
  list(GET case 1 q)
  list(GET case 2 msg)
  add_test(NAME model_cli.rejects_${name}
           COMMAND sh -c "out=$($<TARGET_FILE:cocarry-model> fk --q '${q}' 2>&1); rc=$?; echo \"$out\"; test $rc -eq 2 && echo \"$out\" | grep -q \"${msg}\"")
endforeach()
add_test(NAME model_cli.rejects_missing_urdf COMMAND sh -c "$<TARGET_FILE:cocarry-model> fk --q ${q0} --urdf /nonexistent.urdf 2>&1 | grep -q \"cannot open the file\"")
