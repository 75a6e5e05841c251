:- module(model_file_errors,
          [ model_error/3,              % +File, +Line, +Message
            model_error/4,              % +File, +Line, +Format, +Args
            term_text/2                 % +Term, -Text
          ]).

/** <module> Model files: how their errors are raised and worded

A damaged model file raises `error(lead1_model_file(File, Line, Message), _)` (Line 0
when no line can be named); a file that cannot be written raises
`error(lead1_output(File, Reason), _)`. Terms quoted in a message are written by
term_text/2: quoted, their variables named A, B, ... (never `_123`).
*/

%!  model_error(+File, +Line, +Message) is det.
%!  model_error(+File, +Line, +Format, +Args) is det.
%
%   Throw the error of a damaged model file.
model_error(File, Line, Message) :-
    throw(error(lead1_model_file(File, Line, Message), _)).

model_error(File, Line, Format, Args) :-
    format(atom(Message), Format, Args),
    model_error(File, Line, Message).

%!  term_text(+Term, -Text:atom) is det.
%
%   Term as a message quotes it: written with writeq's quoting, its variables named
%   A, B, ... rather than `_123`.
term_text(Term, Text) :-
    copy_term_nat(Term, Copy),
    numbervars(Copy, 0, _),
    format(atom(Text), '~W', [Copy, [quoted(true), numbervars(true), spacing(next_argument)]]).

:- multifile prolog:message//1.
prolog:message(error(lead1_output(File, Reason), _)) -->
    [ '~w: cannot write model file: ~w'-[File, Reason] ].
prolog:message(error(lead1_model_file(File, Line, Message), _)) -->
    (   { Line > 0 }
    ->  [ '~w:~d: ~w'-[File, Line, Message] ]
    ;   [ '~w: ~w'-[File, Message] ]
    ).
