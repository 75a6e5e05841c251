:- module(rules,
          [ save_model/2,               % +Model, +File
            load_model/2,               % +Model, +File
            model_tree_list/2,          % +Model, -Cells
            put_model_tree_list/2,      % +Model, +Cells
            clear_model_trees/1,        % +Model
            goal_clauses/2,             % +Model, -Clauses
            goal_example_clauses/2,     % +Model, -Clauses
            set_goal_clauses/2,         % +Model, +Clauses
            goal_support_predicate/1    % ?Name/Arity
          ]).
:- reexport(model_file/write, [save_model/2]).
:- reexport(model_file/read, [load_model/2]).
:- reexport(model_file/goal_clauses, [goal_clauses/2, goal_example_clauses/2,
                                      set_goal_clauses/2, goal_support_predicate/1]).
:- reexport(bridge_forms, [model_tree_list/2, put_model_tree_list/2, clear_model_trees/1]).
:- reexport(vocabulary, [set_model_shape/3, model_shape/3]).
:- use_module(learner/tree, []).

/** <module> Model files and the bridge forms of trees: one name for the modules behind

A learned world model is one decision tree per percept cell (learner/tree.pl). This
module is the face that lead1_api.pl and the tests load; each concern is a module of
its own:

  - model_file/write.pl: save_model/2, a model as a model file (docs/formats.md), every
    clause a term written by portray_clause/3;
  - model_file/read.pl: load_model/2, a model file read back as terms (never
    consulted) and checked against its own vocabulary;
  - model_file/scan.pl: the byte scan that comes before read_term/3 (UTF-8, bracket
    depth);
  - model_file/next_clauses.pl: a tree as next/4 clauses, and back;
  - model_file/goal_clauses.pl: the goal and failure tests as goal/1 and fail/1 clauses,
    and back;
  - model_file/errors.pl: the errors of damaged files and their wording;
  - bridge_forms.pl: trees as nested lists, as they cross janus.
*/
