% The repository as an SWI-Prolog pack: prolog/ holds its libraries, so that
%   ?- pack_install('/path/to/qbo-prolog').
% (or `swipl pack install .` in a checkout) lets any program
%   :- use_module(library(qbo_wire)).
% and speak the protocol (docs/reference/protocol.md).  tests/prolog/ checks it.
name(qbo_prolog).
version('0.1.0').
title('The Q.bo action protocol\'s client and decision programs (decide.pl, beliefs.pl)').
keywords([robotics, 'decision making', 'atomic actions', tcp]).
author('The qbo-prolog developers', 'https://github.com/qbo-prolog').
home('https://github.com/qbo-prolog/qbo-prolog').
